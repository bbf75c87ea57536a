// qdstar engine: the Godunov SPH force loop (docs/physics.md section 4.1, equations). It gathers each
// pair's two particle states, calls the pure pair function (sph/gsph_pair.hpp) and scatters the result.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "core/particles.hpp"
#include "eos/eos.hpp"
#include "neighbors/kdtree.hpp"
#include "sph/gsph_pair.hpp"
#include "sph/vec.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace qdstar::sph {

/// Per-thread accumulators for the pair loops (each pair is evaluated once, for j > i).
template <int D>
struct PairWorkspace {
  struct Acc {
    std::array<std::vector<double>, D> a;
    std::vector<double> S, vsig;
  };
  std::vector<Acc> acc;
  void reset(int threads, std::size_t n) {
    acc.resize(static_cast<std::size_t>(threads));
    for (auto& t : acc) {
      for (int k = 0; k < D; ++k) t.a[k].assign(n, 0.0);
      t.S.assign(n, 0.0);
      t.vsig.assign(n, 0.0);
    }
  }
};

/// Particle i's state for gsph_pair(); the gradients only where the pair reads them.
template <int D>
inline GsphSide<D> gsph_side(const Particles<D>& p, const eos::MaterialTable& mats, std::size_t i, bool gradients) {
  GsphSide<D> s;
  for (int k = 0; k < D; ++k) s.v[k] = p.v[k][i];
  s.m = p.m[i];
  s.rho = p.rho[i];
  s.p = p.p[i];
  s.c = p.c[i];
  s.h = p.h[i];
  s.gamma = p.gamma[i];
  s.tillotson = mats[p.mat[i]].kind == eos::Kind::kTillotson;
  if (gradients)
    for (int k = 0; k < D; ++k) {
      s.grad_rho[k] = p.grad_rho[k][i];
      s.grad_p[k] = p.grad_p[k][i];
      for (int l = 0; l < D; ++l) s.grad_v[k][l] = p.grad_v[k][l][i];
    }
  return s;
}

/// Godunov SPH accelerations and du/dt (docs/physics.md section 4.1, equations; seed eqs. 8-9):
///   a_i  = - sum_j m_j P*_ij [V2_ij(h_i) gradW(x_ij, sqrt2 h_i) + V2_ij(h_j) gradW(x_ij, sqrt2 h_j)]
///   du_i = - sum_j m_j P*_ij (v*_ij - xdot*_i) . [same],  xdot*_i = v_i + a_i dt/2
/// The second sum is -S_i - xdot*_i . a_i with S_i = sum_j m_j P*_ij v*_ij . [..], so one pass over
/// the pairs suffices; each pair is solved once (j > i) and scattered to both particles through
/// per-thread accumulators (static schedule: deterministic for a given thread count).
/// Fixed particles get a and du too (not applied): they measure the boundary work.
/// ext: an external acceleration (self-gravity) added to a, m/s^2.
template <int D, class K = GaussianGsphKernel<D>>
void gsph_force(Particles<D>& p, const Domain<D>& dom, const neighbors::NeighborList& nl,
                const eos::MaterialTable& mats, const GsphOptions& opt, double dt, PairWorkspace<D>& ws,
                const std::array<std::vector<double>, D>* ext = nullptr) {
  const std::size_t n = p.size();
  const bool gradients = opt.needs_gradients();
  // r^2 / h_max^2 above which both force kernels vanish (K::kSupport h), with a margin so that
  // gsph_pair's own test decides every pair near the edge: a shortcut only, the results are the same.
  constexpr double kOutside = 1.0001 * K::kSupport * K::kSupport;
  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  ws.reset(threads, n);
#pragma omp parallel num_threads(threads)
  {
    int tid = 0;
#ifdef _OPENMP
    tid = omp_get_thread_num();
#endif
    auto& A = ws.acc[static_cast<std::size_t>(tid)];
#pragma omp for schedule(static, 256)
    for (std::size_t i = 0; i < n; ++i) {
      const Vec<D> xi = p.pos(i);
      const GsphSide<D> si = gsph_side<D>(p, mats, i, gradients);
      for (std::size_t s = nl.begin(i); s < nl.end(i); ++s) {
        const auto j = nl.index[s];
        if (j <= i) continue;
        const Vec<D> r = dom.separation(xi, p.pos(j));  // x_i - x_j
        const double r2 = dot<D>(r, r), hmax = std::max(si.h, p.h[j]);
        if (r2 > kOutside * hmax * hmax) continue;  // beyond both force kernels: skip the gather
        const GsphPairRates<D> pr = gsph_pair<D, K>(si, gsph_side<D>(p, mats, j, gradients), r, r2, dt, opt);
        if (!pr.active) continue;
        for (int k = 0; k < D; ++k) {
          A.a[k][i] += pr.a_i[k];
          A.a[k][j] += pr.a_j[k];
        }
        A.S[i] += pr.s_i;
        A.S[j] += pr.s_j;
        A.vsig[i] = std::max(A.vsig[i], pr.vsig);
        A.vsig[j] = std::max(A.vsig[j], pr.vsig);
      }
    }
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      double xa = 0, S = 0, vsig = p.c[i];
      for (int k = 0; k < D; ++k) {
        double a = 0;
        for (const auto& t : ws.acc) a += t.a[k][i];
        const double at = ext ? a + (*ext)[k][i] : a;  // with gravity: xdot* uses the total acceleration
        p.a[k][i] = at;
        xa += (p.v[k][i] + (p.fixed[i] ? 0.0 : 0.5 * dt * at)) * a;
      }
      for (const auto& t : ws.acc) { S += t.S[i]; vsig = std::max(vsig, t.vsig[i]); }
      p.du[i] = -S - xa;
      p.vsig[i] = vsig;
    }
  }
}

}  // namespace qdstar::sph
