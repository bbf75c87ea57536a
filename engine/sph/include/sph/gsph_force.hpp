// qdstar engine: the Godunov SPH force loop (docs/physics.md section 4.1, equations). It gathers each
// pair's two particle states, calls the pure pair function (sph/gsph_pair.hpp) and scatters the result.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/particles.hpp"
#include "eos/eos.hpp"
#include "neighbors/kdtree.hpp"
#include "sph/gsph_block.hpp"
#include "sph/gsph_pair.hpp"
#include "sph/pair_workspace.hpp"
#include "sph/step_set.hpp"
#include "sph/kernel_sums.hpp"
#include "sph/vec.hpp"


namespace qdstar::sph {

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

/// The 3D pair loop of gsph_force() (inside its parallel region): for each particle i, its pairs
/// j > i within reach of a force kernel (r^2 <= outside h_max^2) are gathered, in list order, into a
/// block (structure of arrays) that detail::gsph_block evaluates with vectorised passes; the block's
/// sums go to i, its per-pair results are scattered to the j.
/// With a StepSet (individual time steps): only pairs with an active particle, each block traced with
/// its owner's own step where the owner is active (else the pass's dt); with set->gather, each active
/// particle's whole list, nothing scattered (its own side only).
template <class K, class Acc>
void block_pairs(Particles<3>& p, const Domain<3>& dom, const neighbors::NeighborList& nl, const eos::MaterialTable& mats,
                 const std::vector<double>& tillotson, const GsphOptions& opt, double dt, Acc& A, double outside,
                 const StepSet* set) {
  const bool gradients = opt.needs_gradients();
  // Arrays of the block: r (3), r2, v (3), m, rho, p, c, h, gamma, tillotson, gradients (15),
  // the outputs a_j (3), s_j, vsig, and the block's scratch.
  constexpr std::size_t kIn = 14 + 15, kOut = 5, kArrays = kIn + kOut + detail::GsphBlock::kWork;
  std::vector<double> buf;
  std::vector<std::uint32_t> js;
  const std::size_t n = p.size();
#pragma omp for schedule(static, 256)
  for (std::size_t i = 0; i < n; ++i) {
    const bool own = updates(set, i), gather = set != nullptr && set->gather;
    if (gather && !own) continue;
    const Vec<3> xi = p.pos(i);
    const GsphSide<3> si = gsph_side<3>(p, mats, i, gradients);
    // The list is sorted by index: the pairs j > i are its tail (gathering: the whole list, i
    // itself dropped by the reach test below).
    const std::uint32_t* first = nl.index.get() + nl.begin(i);
    const std::uint32_t* last = nl.index.get() + nl.end(i);
    const std::uint32_t* tail = gather ? first : std::upper_bound(first, last, static_cast<std::uint32_t>(i));
    const std::size_t cap = static_cast<std::size_t>(last - tail);
    if (cap == 0) continue;
    const std::uint8_t* on = set != nullptr && !own ? set->active : nullptr;  // pairs with an active j only
    const auto self = static_cast<std::uint32_t>(i);
    if (buf.size() < kArrays * cap) buf.resize(kArrays * cap);
    if (js.size() < cap) js.resize(cap);
    auto arr = [&](std::size_t k) { return buf.data() + k * cap; };
    double* r[3] = {arr(0), arr(1), arr(2)};
    double* r2 = arr(3);
    const double* x[3] = {p.x[0].data(), p.x[1].data(), p.x[2].data()};
    const double hi = si.h;
    const double* h = p.h.data();
    auto within = [=](double d2, std::uint32_t j) {  // within reach
      const double hmax = std::max(hi, h[j]);
      return !(d2 > outside * hmax * hmax);
    };
    const std::size_t m =
        set == nullptr
            ? detail::gather_within(x, xi.data(), dom.box.data(), tail, cap, r, r2, js.data(), within)
            : detail::gather_within(x, xi.data(), dom.box.data(), tail, cap, r, r2, js.data(),
                                    [=](double d2, std::uint32_t j) {
                                      return within(d2, j) && j != self && (on == nullptr || on[j] != 0);
                                    });
    if (m == 0) continue;
    detail::GsphBlock b;
    b.n = m;
    for (int k = 0; k < 3; ++k) { b.r[k] = r[k]; b.v[k] = arr(4 + k); }
    b.r2 = r2;
    b.m = arr(7); b.rho = arr(8); b.p = arr(9); b.c = arr(10); b.h = arr(11); b.gamma = arr(12); b.tillotson = arr(13);
    for (int k = 0; k < 3; ++k) {
      b.grad_rho[k] = arr(14 + k);
      b.grad_p[k] = arr(17 + k);
      for (int l = 0; l < 3; ++l) b.grad_v[k][l] = arr(20 + 3 * k + l);
      b.a_j[k] = arr(kIn + k);
    }
    b.s_j = arr(kIn + 3);
    b.vsig = arr(kIn + 4);
    b.work = arr(kIn + kOut);
    {  // the j sides (vectorised gathers), columns 4 .. 13 and with gradients 14 .. 28
      const double* src[25] = {p.v[0].data(), p.v[1].data(), p.v[2].data(), p.m.data(), p.rho.data(),
                               p.p.data(), p.c.data(), p.h.data(), p.gamma.data(), tillotson.data()};
      for (int k = 0; k < 3; ++k) {
        src[10 + k] = p.grad_rho[k].data();
        src[13 + k] = p.grad_p[k].data();
        for (int l = 0; l < 3; ++l) src[16 + 3 * k + l] = p.grad_v[k][l].data();
      }
      double* dst[25];
      for (std::size_t f = 0; f < 25; ++f) dst[f] = arr(4 + f);
      static constexpr double kZero[25] = {};
      detail::gather_columns(src, kZero, gradients ? 25 : 10, js.data(), m, dst);
    }
    detail::GsphBlockSums sums;
    detail::gsph_block(K::Density::kFamily, si, b, opt, own && set != nullptr ? set->step(i, dt) : dt, sums);
    for (int k = 0; k < 3; ++k) A.a[k][i] += sums.a[k];
    A.S[i] += sums.s;
    A.vsig[i] = std::max(A.vsig[i], sums.vsig);
    if (gather) continue;
    for (std::size_t s = 0; s < m; ++s) {
      const std::uint32_t j = js[s];
      for (int k = 0; k < 3; ++k) A.a[k][j] += b.a_j[k][s];
      A.S[j] += b.s_j[s];
      A.vsig[j] = std::max(A.vsig[j], b.vsig[s]);
    }
  }
}

/// Godunov SPH accelerations and du/dt (docs/physics.md section 4.1, equations; seed eqs. 8-9):
///   a_i  = - sum_j m_j P*_ij [V2_ij(h_i) gradW(x_ij, sqrt2 h_i) + V2_ij(h_j) gradW(x_ij, sqrt2 h_j)]
///   du_i = - sum_j m_j P*_ij (v*_ij - xdot*_i) . [same],  xdot*_i = v_i + a_i dt/2
/// The second sum is -S_i - xdot*_i . a_i with S_i = sum_j m_j P*_ij v*_ij . [..], so one pass over
/// the pairs suffices; each pair is solved once (j > i) and scattered to both particles through
/// per-thread accumulators (static schedule: deterministic for a given thread count).
/// Fixed particles get a and du too (not applied): they measure the boundary work.
/// ext: an external acceleration (self-gravity) added to a, m/s^2. set (individual time steps,
/// sph/step_set.hpp): only the active particles get new a, du/dt and vsig, each with its own dt in
/// xdot*; the others keep theirs.
template <int D, class K = GaussianGsphKernel<D>>
void gsph_force(Particles<D>& p, const Domain<D>& dom, const neighbors::NeighborList& nl,
                const eos::MaterialTable& mats, const GsphOptions& opt, double dt, PairWorkspace<D>& ws,
                const std::array<std::vector<double>, D>* ext = nullptr, const StepSet* set = nullptr) {
  const std::size_t n = p.size();
  const bool gradients = opt.needs_gradients();
  // r^2 / h_max^2 above which both force kernels vanish (K::kSupport h), with a margin so that
  // gsph_pair's own test decides every pair near the edge: a shortcut only, the results are the same.
  constexpr double kOutside = 1.0001 * K::kSupport * K::kSupport;
  const int threads = PairWorkspace<D>::max_threads();
  ws.reset(threads, n);
#pragma omp parallel num_threads(threads)
  {
    auto& A = ws.mine();
    if constexpr (D == 3) {
#pragma omp for schedule(static)
      for (std::size_t j = 0; j < n; ++j) ws.tillotson[j] = mats[p.mat[j]].kind == eos::Kind::kTillotson ? 1.0 : 0.0;
      block_pairs<K>(p, dom, nl, mats, ws.tillotson, opt, dt, A, kOutside, set);
    } else {
    const bool gather = set != nullptr && set->gather;
#pragma omp for schedule(static, 256)
    for (std::size_t i = 0; i < n; ++i) {
      const bool own = updates(set, i);
      if (gather && !own) continue;
      const Vec<D> xi = p.pos(i);
      const GsphSide<D> si = gsph_side<D>(p, mats, i, gradients);
      const double dti = own && set != nullptr ? set->step(i, dt) : dt;
      for (std::size_t s = nl.begin(i); s < nl.end(i); ++s) {
        const auto j = nl.index[s];
        if (gather ? j == i : j <= i) continue;
        if (!own && !updates(set, j)) continue;  // neither particle is updated
        const Vec<D> r = dom.separation(xi, p.pos(j));  // x_i - x_j
        const double r2 = dot<D>(r, r), hmax = std::max(si.h, p.h[j]);
        if (r2 > kOutside * hmax * hmax) continue;  // beyond both force kernels: skip the gather
        const GsphPairRates<D> pr = gsph_pair<D, K>(si, gsph_side<D>(p, mats, j, gradients), r, r2, dti, opt);
        if (!pr.active) continue;
        for (int k = 0; k < D; ++k) A.a[k][i] += pr.a_i[k];
        A.S[i] += pr.s_i;
        A.vsig[i] = std::max(A.vsig[i], pr.vsig);
        if (gather) continue;
        for (int k = 0; k < D; ++k) A.a[k][j] += pr.a_j[k];
        A.S[j] += pr.s_j;
        A.vsig[j] = std::max(A.vsig[j], pr.vsig);
      }
    }
    }
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      if (!updates(set, i)) continue;
      const double dti = set != nullptr ? set->step(i, dt) : dt;
      double xa = 0;
      for (int k = 0; k < D; ++k) {
        const double a = ws.a(k, i);
        const double at = ext ? a + (*ext)[k][i] : a;  // with gravity: xdot* uses the total acceleration
        p.a[k][i] = at;
        xa += (p.v[k][i] + (p.fixed[i] ? 0.0 : 0.5 * dti * at)) * a;
      }
      p.du[i] = -ws.S(i) - xa;
      p.vsig[i] = ws.vsig(i, p.c[i]);
    }
  }
}

}  // namespace qdstar::sph
