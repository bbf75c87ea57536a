// qdstar engine: the loops over particles for the hydro schemes. Physics kernels are in
// kernel.hpp, gsph_pair.hpp and pair_solver.hpp; this file owns the loops and the threading.
//   density_pass    rho_i = sum_j m_j W(x_i - x_j, h_i) (seed eq. 1), h_i = eta (m_i/rho_i)^(1/d)
//   gradient_pass   linearly exact (matrix-corrected) SPH gradients of rho, P, v
//   gsph_force      Inutsuka 2002 / seed eqs. 8-9 with the time-centred velocity
//   sph_force       standard SPH with Monaghan viscosity (seed eqs. 3, 4, 7)
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "core/particles.hpp"
#include "eos/eos.hpp"
#include "neighbors/kdtree.hpp"
#include "sph/gsph_pair.hpp"
#include "sph/kernel.hpp"
#include "sph/pair_solver.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace qdstar::sph {

template <int D>
inline double dot(const Vec<D>& a, const Vec<D>& b) {
  double s = 0;
  for (int k = 0; k < D; ++k) s += a[k] * b[k];
  return s;
}

/// Solve rho_i and h_i together by Newton iteration on rho_sum(h) = m (eta/h)^d. Fixed particles
/// keep their density. Returns the index of the first particle whose iteration did not reach a
/// relative residual of 1e-6 in 30 steps (its rho and h are then those of the last step), or n.
template <int D, class K>
std::size_t density_pass(Particles<D>& p, const Domain<D>& dom, const neighbors::NeighborList& nl, double eta,
                         double h_max = std::numeric_limits<double>::infinity()) {
  const std::size_t n = p.size();
  std::size_t unconverged = n;
#pragma omp parallel
  {
    std::vector<double> r2s;
#pragma omp for schedule(dynamic, 64) reduction(min : unconverged)
    for (std::size_t i = 0; i < n; ++i) {
      if (p.fixed[i]) continue;
      const Vec<D> xi = p.pos(i);
      r2s.clear();
      for (std::size_t s = nl.offset[i]; s < nl.offset[i + 1]; ++s) {
        const auto j = nl.index[s];
        const Vec<D> d = dom.separation(xi, p.pos(j));
        r2s.push_back(dot<D>(d, d));
      }
      double h = p.h[i];
      const double mi = p.m[i];
      double rho = 0, residual = 0;
      for (int it = 0; it < 30; ++it) {
        double sum = mi * K::w(0.0, h), dsum = mi * K::dw_dh(0.0, h);
        std::size_t s = nl.offset[i];
        for (double r2 : r2s) {
          const double mj = p.m[nl.index[s++]];
          double wv, dwh;
          K::w_and_dh(r2, h, wv, dwh);
          sum += mj * wv;
          dsum += mj * dwh;
        }
        double eh = eta / h, target = mi;
        for (int k = 0; k < D; ++k) target *= eh;
        const double f = sum - target;
        const double df = dsum + D * target / h;
        rho = sum;
        residual = std::abs(f) / target;
        if (residual < 1e-10) break;
        double hn = h - f / df;
        // rho_sum h^d grows with h, so the root lies below h where f > 0 and above where f < 0; a
        // Newton step the other way (df < 0 where the sum falls steeply) is replaced by a bracket step.
        if (f > 0 && hn > h) hn = 0.8 * h;
        if (f < 0 && hn < h) hn = 1.25 * h;
        if (!(hn > 0.5 * h)) hn = 0.5 * h;  // also catches NaN
        if (hn > 1.5 * h) hn = 1.5 * h;
        // A particle that has left its neighbours (ejecta, vapour) stops at h_max with the density of
        // what is left within reach: it is detached, not unconverged.
        if (hn >= h_max && h >= h_max && f < 0) { residual = 0; break; }
        if (hn > h_max) hn = h_max;
        if (it == 29) break;  // keep h consistent with rho
        h = hn;
      }
      p.rho[i] = rho;
      p.h[i] = h;
      if (!(residual < 1e-6)) unconverged = std::min(unconverged, i);
    }
  }
  return unconverged;
}

/// Pressure, sound speed and effective gamma from the EOS of each particle's material.
template <int D>
void eos_pass(Particles<D>& p, const eos::MaterialTable& mats) {
  const std::size_t n = p.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const eos::Material& mat = mats[p.mat[i]];
    const eos::State st = eos::evaluate(mat, p.rho[i], p.u[i]);
    p.p[i] = st.p;
    p.c[i] = std::sqrt(st.c2);
    p.gamma[i] = mat.kind == eos::Kind::kIdealGas ? mat.ideal.gamma
                                                  : eos::effective_gamma(p.rho[i], st.p, st.c2, 1.0e3);
  }
}

/// Invert a DxD matrix in place; returns false if it is ill-conditioned.
template <int D>
bool invert(std::array<std::array<double, D>, D>& M) {
  if constexpr (D == 1) {
    if (!(std::abs(M[0][0]) > 1e-3)) return false;
    M[0][0] = 1.0 / M[0][0];
    return true;
  } else if constexpr (D == 2) {
    const double det = M[0][0] * M[1][1] - M[0][1] * M[1][0];
    if (!(std::abs(det) > 1e-3)) return false;
    const double a = M[0][0];
    M[0][0] = M[1][1] / det; M[1][1] = a / det;
    M[0][1] = -M[0][1] / det; M[1][0] = -M[1][0] / det;
    return true;
  } else {
    const auto& m = M;
    const double c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    const double c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    const double c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    const double det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    if (!(std::abs(det) > 1e-3)) return false;
    std::array<std::array<double, 3>, 3> r;
    r[0][0] = c00; r[1][0] = c01; r[2][0] = c02;
    r[0][1] = m[0][2] * m[2][1] - m[0][1] * m[2][2];
    r[1][1] = m[0][0] * m[2][2] - m[0][2] * m[2][0];
    r[2][1] = m[0][1] * m[2][0] - m[0][0] * m[2][1];
    r[0][2] = m[0][1] * m[1][2] - m[0][2] * m[1][1];
    r[1][2] = m[0][2] * m[1][0] - m[0][0] * m[1][2];
    r[2][2] = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) M[a][b] = r[a][b] / det;
    return true;
  }
}

/// Gradients of rho, P and v with the linear-exactness correction: grad q = M^-T sum_j V_j (q_j - q_i)
/// grad W_ij, M = sum_j V_j (x_j - x_i) (x) grad W_ij (falls back to M = I where M is singular).
template <int D, class K>
void gradient_pass(Particles<D>& p, const Domain<D>& dom, const neighbors::NeighborList& nl) {
  const std::size_t n = p.size();
#pragma omp parallel for schedule(dynamic, 64)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec<D> xi = p.pos(i);
    const double h = p.h[i];
    std::array<std::array<double, D>, D> M{};
    Vec<D> g_rho{}, g_p{};
    std::array<Vec<D>, D> g_v{};
    for (std::size_t s = nl.offset[i]; s < nl.offset[i + 1]; ++s) {
      const auto j = nl.index[s];
      const Vec<D> r = dom.separation(xi, p.pos(j));  // x_i - x_j
      const double r2 = dot<D>(r, r);
      const double f = K::dw_over_r(r2, h);
      if (f == 0.0) continue;
      const double Vj = p.m[j] / p.rho[j];
      const double drho = p.rho[j] - p.rho[i], dp = p.p[j] - p.p[i];
      for (int l = 0; l < D; ++l) {
        const double gw = Vj * f * r[l];
        for (int k = 0; k < D; ++k) M[k][l] -= r[k] * gw;
        g_rho[l] += drho * gw;
        g_p[l] += dp * gw;
        for (int k = 0; k < D; ++k) g_v[k][l] += (p.v[k][j] - p.v[k][i]) * gw;
      }
    }
    const bool corrected = invert<D>(M);
    auto apply = [&](const Vec<D>& b) {
      if (!corrected) return b;
      Vec<D> out{};
      for (int l = 0; l < D; ++l)
        for (int k = 0; k < D; ++k) out[l] += M[k][l] * b[k];  // (M^-1)^T b
      return out;
    };
    const Vec<D> gr = apply(g_rho), gp = apply(g_p);
    for (int l = 0; l < D; ++l) { p.grad_rho[l][i] = gr[l]; p.grad_p[l][i] = gp[l]; }
    for (int k = 0; k < D; ++k) {
      const Vec<D> gv = apply(g_v[k]);
      for (int l = 0; l < D; ++l) p.grad_v[k][l][i] = gv[l];
    }
  }
}

struct GsphOptions {
  int order = 2;
  scene::Interpolation interpolation = scene::Interpolation::kLinear;
  PairSolver solver;
  /// Drop the pair to first order when min(c_i, c_j) < kFirstOrderFactor (u_L - u_R) (PySPH's test).
  double first_order_factor = 3.0;
};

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

/// One GSPH pair (i right, j left; r = x_i - x_j): the symmetric scalar Q with
/// a_i -= m_j Q r, a_j += m_i Q r, and the interface velocity u* along e = r/|r|.
template <int D>
inline bool gsph_pair(const Particles<D>& p, const eos::MaterialTable& mats, const GsphOptions& opt,
                      std::size_t i, std::size_t j, const Vec<D>& r, double r2, double dt, double& Q,
                      double& ustar) {
  using K = GaussianForceKernel<D>;
  constexpr double kSqrt2 = std::numbers::sqrt2;
  const double hi = p.h[i], hj = p.h[j];
  const double gwi = K::dw_over_r(r2, kSqrt2 * hi);
  const double gwj = hj == hi ? gwi : K::dw_over_r(r2, kSqrt2 * hj);
  if (gwi == 0.0 && gwj == 0.0) return false;
  const bool second = opt.order >= 2;
  const bool cubic = opt.interpolation == scene::Interpolation::kCubic;
  const double ds = std::sqrt(r2);
  Vec<D> e;
  for (int k = 0; k < D; ++k) e[k] = r[k] / ds;
  const double rhoi = p.rho[i], rhoj = p.rho[j], Vi = 1.0 / rhoi, Vj = 1.0 / rhoj;
  double uj = 0, ui = 0;
  for (int k = 0; k < D; ++k) { uj += p.v[k][j] * e[k]; ui += p.v[k][i] * e[k]; }
  // Left state = j, right state = i (s runs along e from j to i).
  riemann::State L{rhoj, uj, p.p[j], p.c[j]};
  riemann::State R{rhoi, ui, p.p[i], p.c[i]};
  double srho_i = 0, srho_j = 0;
  if (second || cubic)
    for (int k = 0; k < D; ++k) { srho_i += p.grad_rho[k][i] * e[k]; srho_j += p.grad_rho[k][j] * e[k]; }
  if (second && std::min(L.c, R.c) >= opt.first_order_factor * (L.u - R.u)) {
    // MUSCL-type reconstruction at the interface, traced back half a step (physics.md section 1).
    double sp_i = 0, sp_j = 0, su_i = 0, su_j = 0;
    for (int k = 0; k < D; ++k) {
      sp_i += p.grad_p[k][i] * e[k];
      sp_j += p.grad_p[k][j] * e[k];
      for (int l = 0; l < D; ++l) {
        su_i += e[k] * p.grad_v[k][l][i] * e[l];
        su_j += e[k] * p.grad_v[k][l][j] * e[l];
      }
    }
    if (su_i * su_j < 0) { su_i = 0; su_j = 0; }
    const double ti = trace_distance(ds, R.c, dt), tj = trace_distance(ds, L.c, dt);
    const double prho = (rhoi - rhoj) / ds, pp = (R.p - L.p) / ds, pu = (R.u - L.u) / ds;
    const double rl = rhoj + limited_slope(srho_j, prho) * tj;
    const double rr = rhoi - limited_slope(srho_i, prho) * ti;
    const double pl = L.p + limited_slope(sp_j, pp) * tj;
    const double pr = R.p - limited_slope(sp_i, pp) * ti;
    L.u += limited_slope(su_j, pu) * tj;
    R.u -= limited_slope(su_i, pu) * ti;
    if (rl > 0) L.rho = rl;
    if (rr > 0) R.rho = rr;
    if (pl > 0 || L.p <= 0) L.p = pl;
    if (pr > 0 || R.p <= 0) R.p = pr;
  }
  const bool till = mats[p.mat[i]].kind == eos::Kind::kTillotson || mats[p.mat[j]].kind == eos::Kind::kTillotson;
  const riemann::Star st = opt.solver.solve(L, R, p.gamma[j], p.gamma[i], till);
  double v2i, v2j;
  switch (opt.interpolation) {
    case scene::Interpolation::kPoint:
      v2i = v2_point(rhoi);
      v2j = v2_point(rhoj);
      break;
    case scene::Interpolation::kCubic: {
      const double dVa = -srho_j * Vj * Vj, dVb = -srho_i * Vi * Vi;
      v2i = v2_cubic(Vj, Vi, dVa, dVb, ds, hi);
      v2j = hj == hi ? v2i : v2_cubic(Vj, Vi, dVa, dVb, ds, hj);
      break;
    }
    case scene::Interpolation::kLinear:
    default:
      v2i = v2_linear(Vi, Vj, ds, hi);
      v2j = hj == hi ? v2i : v2_linear(Vi, Vj, ds, hj);
      break;
  }
  Q = st.p * (v2i * gwi + v2j * gwj);
  ustar = st.u;
  return true;
}

/// Godunov SPH accelerations and du/dt (physics.md section 1; seed eqs. 8-9):
///   a_i  = - sum_j m_j P*_ij [V2_ij(h_i) gradW(x_ij, sqrt2 h_i) + V2_ij(h_j) gradW(x_ij, sqrt2 h_j)]
///   du_i = - sum_j m_j P*_ij (v*_ij - xdot*_i) . [same],  xdot*_i = v_i + a_i dt/2
/// The second sum is -S_i - xdot*_i . a_i with S_i = sum_j m_j P*_ij v*_ij . [..], so one pass over
/// the pairs suffices; each pair is solved once (j > i) and scattered to both particles through
/// per-thread accumulators (static schedule: deterministic for a given thread count).
/// Fixed particles get a and du too (not applied): they measure the boundary work.
template <int D>
void gsph_force(Particles<D>& p, const Domain<D>& dom, const neighbors::NeighborList& nl,
                const eos::MaterialTable& mats, const GsphOptions& opt, double dt, PairWorkspace<D>& ws,
                const std::array<std::vector<double>, D>* ext = nullptr) {
  const std::size_t n = p.size();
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
      for (std::size_t s = nl.offset[i]; s < nl.offset[i + 1]; ++s) {
        const auto j = nl.index[s];
        if (j <= i) continue;
        const Vec<D> r = dom.separation(xi, p.pos(j));  // x_i - x_j
        const double r2 = dot<D>(r, r);
        double Q, ustar;
        if (!gsph_pair<D>(p, mats, opt, i, j, r, r2, dt, Q, ustar)) continue;
        const double ds = std::sqrt(r2);
        double w = 0;
        for (int k = 0; k < D; ++k) {
          A.a[k][i] -= p.m[j] * Q * r[k];
          A.a[k][j] += p.m[i] * Q * r[k];
          w += (p.v[k][i] - p.v[k][j]) * r[k];
        }
        A.S[i] += p.m[j] * Q * ustar * ds;
        A.S[j] -= p.m[i] * Q * ustar * ds;
        const double vs = p.c[i] + p.c[j] - 3.0 * std::min(0.0, w / ds);
        A.vsig[i] = std::max(A.vsig[i], vs);
        A.vsig[j] = std::max(A.vsig[j], vs);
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

struct SphOptions {
  double alpha = 1.0, beta = 2.0;  ///< Monaghan (1992) viscosity coefficients (seed eq. 7)
};

/// Monaghan viscosity Pi_ij (seed eq. 7): mu = h (v_ij . x_ij)/(x_ij^2 + 0.01 h^2) for approaching pairs.
inline double monaghan_pi(double vr, double r2, double h, double c, double rho, const SphOptions& o) {
  if (vr >= 0) return 0.0;
  const double mu = h * vr / (r2 + 0.01 * h * h);
  return (-o.alpha * c * mu + o.beta * mu * mu) / rho;
}

/// Standard SPH (seed eqs. 3, 4, 7) with the symmetrised kernel gradient. Two passes: accelerations,
/// then du/dt with the time-centred velocities xdot* = v + a dt/2 of both particles, which makes the
/// update conserve total energy to round-off (the pairwise work terms cancel exactly).
template <int D>
void sph_force(Particles<D>& p, const Domain<D>& dom, const neighbors::NeighborList& nl, const SphOptions& opt,
               double dt, const std::array<std::vector<double>, D>* ext = nullptr) {
  using K = WendlandC2Kernel<D>;
  const std::size_t n = p.size();
  auto pair = [&](std::size_t i, std::size_t j, Vec<D>& r, double& F, double& gw, double& w) {
    r = dom.separation(p.pos(i), p.pos(j));
    const double r2 = dot<D>(r, r);
    gw = 0.5 * (K::dw_over_r(r2, p.h[i]) + K::dw_over_r(r2, p.h[j]));
    if (gw == 0.0) return false;
    double vr = 0;
    for (int k = 0; k < D; ++k) vr += (p.v[k][i] - p.v[k][j]) * r[k];
    w = vr / std::sqrt(r2);
    const double pi = monaghan_pi(vr, r2, 0.5 * (p.h[i] + p.h[j]), 0.5 * (p.c[i] + p.c[j]),
                                  0.5 * (p.rho[i] + p.rho[j]), opt);
    F = p.p[i] / (p.rho[i] * p.rho[i]) + p.p[j] / (p.rho[j] * p.rho[j]) + pi;
    return true;
  };
#pragma omp parallel for schedule(dynamic, 64)
  for (std::size_t i = 0; i < n; ++i) {
    Vec<D> acc{};
    double vsig = p.c[i];
    for (std::size_t s = nl.offset[i]; s < nl.offset[i + 1]; ++s) {
      const auto j = nl.index[s];
      Vec<D> r;
      double F, gw, w;
      if (!pair(i, j, r, F, gw, w)) continue;
      for (int k = 0; k < D; ++k) acc[k] -= p.m[j] * F * gw * r[k];
      vsig = std::max(vsig, p.c[i] + p.c[j] - 3.0 * std::min(0.0, w));
    }
    for (int k = 0; k < D; ++k) p.a[k][i] = ext ? acc[k] + (*ext)[k][i] : acc[k];
    p.vsig[i] = vsig;
  }
  auto xdot = [&](std::size_t i, int k) { return p.v[k][i] + (p.fixed[i] ? 0.0 : 0.5 * dt * p.a[k][i]); };
#pragma omp parallel for schedule(dynamic, 64)
  for (std::size_t i = 0; i < n; ++i) {
    double du = 0;
    for (std::size_t s = nl.offset[i]; s < nl.offset[i + 1]; ++s) {
      const auto j = nl.index[s];
      Vec<D> r;
      double F, gw, w;
      if (!pair(i, j, r, F, gw, w)) continue;
      double vg = 0;
      for (int k = 0; k < D; ++k) vg += (xdot(i, k) - xdot(j, k)) * gw * r[k];
      du += 0.5 * p.m[j] * F * vg;
    }
    p.du[i] = du;
  }
}

}  // namespace qdstar::sph
