// qdstar engine: the Godunov SPH pair interaction as small pure functions (Inutsuka 2002; seed eqs.
// 8-9; docs/physics.md section 4, Godunov SPH). gsph_pair() is a function of the two particles' states
// alone; the loop that gathers them and scatters the result is sph/gsph_force.hpp.
//
// Pair geometry: e = (x_i - x_j)/|x_i - x_j|, s runs along e, so j sits on the left (smaller s) and
// i on the right; ds = |x_i - x_j| (m). V = 1/rho is the specific volume (m^3/kg).
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "core/particles.hpp"
#include "riemann/riemann.hpp"
#include "sph/gsph_kernel.hpp"
#include "sph/options.hpp"
#include "sph/pair_solver.hpp"

namespace qdstar::sph {

/// V_ij^2 for the point ("delta") interpolation: 1/rho^2 of the particle whose h is used.
[[gnu::always_inline]] inline double v2_point(double rho_own) { return 1.0 / (rho_own * rho_own); }

/// V_ij^2(h) for linear interpolation of V between the pair (Inutsuka 2002 eq. 64 form):
/// C = (V_i - V_j)/ds, D = (V_i + V_j)/2, V^2 = h^2 C^2 / 4 + D^2. h here is the family's h_V
/// (sph/gsph_kernel.hpp): the smoothing length for the Gaussian.
[[gnu::always_inline]] inline double v2_linear(double Vi, double Vj, double ds, double h) {
  const double C = (Vi - Vj) / ds;
  const double Dm = 0.5 * (Vi + Vj);
  return 0.25 * h * h * C * C + Dm * Dm;
}

/// V_ij^2(h) for cubic (Hermite) interpolation using dV/ds at both ends: particle a = j at -ds/2,
/// b = i at +ds/2; dVa, dVb are dV/ds (s along e). Gaussian moments <s^2> = h^2/4,
/// <s^4> = 3 h^4/16, <s^6> = 15 h^6/64 (docs/physics.md section 4.2, V^2 interpolation).
[[gnu::always_inline]] inline double v2_cubic(double Va, double Vb, double dVa, double dVb, double ds, double h) {
  const double ds2 = ds * ds;
  const double A = -2.0 * (Vb - Va) / (ds2 * ds) + (dVa + dVb) / ds2;
  const double B = (dVb - dVa) / (2.0 * ds);
  const double C = 1.5 * (Vb - Va) / ds - 0.25 * (dVa + dVb);
  const double Dm = 0.5 * (Va + Vb) - (dVb - dVa) * ds / 8.0;
  const double h2 = h * h;
  const double v2 = (15.0 / 64.0) * h2 * h2 * h2 * A * A + (3.0 / 16.0) * h2 * h2 * (2.0 * A * C + B * B) +
                    0.25 * h2 * (2.0 * B * Dm + C * C) + Dm * Dm;
  // <V^2> is a Gaussian mean of a square, hence > 0; cancellation in the high moments (ds << h)
  // can spoil that, and the floor D^2/4 keeps the pair force from vanishing there.
  return max_v(v2, 0.25 * Dm * Dm);
}

/// Monotonicity-constrained slope along the pair (MUSCL type; docs/physics.md section 4.3, Riemann states and
/// second-order reconstruction): the particle's own slope dq/ds is kept only if it has the sign of the pair
/// difference (q_i - q_j)/ds, and limited to twice it, so
/// that a value reconstructed half-way lies between q_j and q_i (no new extrema).
[[gnu::always_inline]] inline double limited_slope(double own, double pair) {
  const double limited = own > 0 ? min_v(own, 2.0 * pair) : max_v(own, 2.0 * pair);
  return own * pair <= 0.0 ? 0.0 : limited;
}

/// Half-step characteristic tracing distance (ds/2 - c dt/2), never negative (docs/physics.md section 4.3,
/// second-order reconstruction).
[[gnu::always_inline]] inline double trace_distance(double ds, double c, double dt) { return max_v(0.0, 0.5 * (ds - c * dt)); }

struct GsphOptions {
  int order = 2;  ///< 1: first order; 2: MUSCL reconstruction with half-step tracing
  Interpolation interpolation = Interpolation::kLinear;
  PairSolver solver;
  /// Drop the pair to first order when min(c_i, c_j) < first_order_factor (u_L - u_R) (PySPH's test).
  double first_order_factor = 3.0;
  /// The pair reads the particles' gradients (the gradient pass must run).
  bool needs_gradients() const { return order >= 2 || interpolation == Interpolation::kCubic; }
};

/// One particle of a GSPH pair: what the interaction reads of it. Its position enters only through
/// the pair separation r = x_i - x_j, which the caller takes from the domain (periodic wrap).
template <int D>
struct GsphSide {
  Vec<D> v{};               ///< velocity, m/s
  double m = 0;             ///< mass, kg
  double rho = 0;           ///< density, kg/m^3
  double p = 0;             ///< pressure, Pa
  double c = 0;             ///< sound speed, m/s
  double h = 0;             ///< smoothing length of the density kernel, m
  double gamma = 0;         ///< ideal-gas gamma, or the effective gamma rho c^2/P of a Tillotson particle
  bool tillotson = false;   ///< the particle's material has a Tillotson EOS
  Vec<D> grad_rho{};        ///< corrected grad rho, kg/m^4 (read when GsphOptions::needs_gradients())
  Vec<D> grad_p{};          ///< corrected grad P, Pa/m (order 2)
  std::array<Vec<D>, D> grad_v{};  ///< grad_v[k][l] = d v_k / d x_l, 1/s (order 2)
};

/// What one pair adds to its two particles (docs/physics.md section 4.1, equations, "One pass"):
///   a_i = -m_j Q r, a_j = m_i Q r,  s_i = m_j Q u* ds, s_j = -m_i Q u* ds,
/// with Q = P* [V2(h_i) g_i + V2(h_j) g_j], g = (1/r) dW_F/dr; then du_i/dt = -S_i - xdot*_i . a_i with
/// S_i the sum of the s_i over the pairs. vsig is the pair's signal speed for the time step.
template <int D>
struct GsphPairRates {
  bool active = false;  ///< false: the pair lies outside both force kernels, everything below is 0
  Vec<D> a_i{}, a_j{};  ///< acceleration contributions, m/s^2
  double s_i = 0, s_j = 0;  ///< contributions to S_i, S_j, W/kg
  double vsig = 0;      ///< c_i + c_j - 3 min(0, (v_i - v_j) . e), m/s
  double pstar = 0;     ///< P*, Pa
  double ustar = 0;     ///< u* along e, m/s
};

/// A pair's Riemann problem at the interface and the geometry its rates read (gsph_interface()).
struct GsphInterface {
  riemann::State L, R;           ///< left (j) and right (i) states after reconstruction, c from the particles
  double ds = 0;                 ///< |x_i - x_j|, m
  double gwi = 0, gwj = 0;       ///< (1/r) dW_F/dr of the force kernel at h_i and at h_j, m^-(d+2)
  double srho_i = 0, srho_j = 0;  ///< d rho / ds of each particle along e, kg/m^4 (read where gradients are)
};

/// The first half of a GSPH pair: kernel gradients, the states along e and their MUSCL-type
/// reconstruction at the interface traced back half a step (docs/physics.md section 4.3, second-order
/// reconstruction). Written with selects, not branches, so that the vectorised pair loop runs it.
/// gradients: the sides carry their gradients (GsphOptions::needs_gradients()); second: second order
/// (opt.order >= 2, which needs the gradients). Side: GsphSide<D> or a type with the same members.
/// The stages take their arguments by value: in an omp simd loop, a local passed by reference would
/// be kept in memory per lane.
/// gwi, gwj: (1/r) dW_F/dr of the force kernel at h_i and at h_j (K::force_dw_over_r; the caller
/// computes them, so that a pair outside both kernels is skipped before this work).
template <int D, class K, class Side>
[[gnu::always_inline]] inline GsphInterface gsph_interface(const Side si, const Side sj, const Vec<D> r, double r2,
                                                         double gwi, double gwj, double dt, const GsphOptions& opt,
                                                         bool gradients, bool second) {
  GsphInterface f;
  f.gwi = gwi;
  f.gwj = gwj;
  const double ds = std::sqrt(r2);
  f.ds = ds;
  Vec<D> e;
  for (int k = 0; k < D; ++k) e[k] = r[k] / ds;
  const double rhoi = si.rho, rhoj = sj.rho;
  double uj = 0, ui = 0;
  for (int k = 0; k < D; ++k) { uj += sj.v[k] * e[k]; ui += si.v[k] * e[k]; }
  // Left state = j, right state = i (s runs along e from j to i).
  f.L = riemann::State{rhoj, uj, sj.p, sj.c};
  f.R = riemann::State{rhoi, ui, si.p, si.c};
  if (!gradients) return f;
  double srho_i = 0, srho_j = 0, sp_i = 0, sp_j = 0, su_i = 0, su_j = 0;
  for (int k = 0; k < D; ++k) {
    srho_i += si.grad_rho[k] * e[k];
    srho_j += sj.grad_rho[k] * e[k];
    sp_i += si.grad_p[k] * e[k];
    sp_j += sj.grad_p[k] * e[k];
    for (int l = 0; l < D; ++l) {
      su_i += e[k] * si.grad_v[k][l] * e[l];
      su_j += e[k] * sj.grad_v[k][l] * e[l];
    }
  }
  f.srho_i = srho_i;
  f.srho_j = srho_j;
  if (!second) return f;
  // Second order where the pair is not strongly converging (PySPH's test), else first order. (Each
  // choice is a select on a comparison, none kept in a bool: bool values stop the loop vectorising.)
  riemann::State L = f.L, R = f.R;
  const double cmin = min_v(L.c, R.c), converging = opt.first_order_factor * (L.u - R.u);
  const double su_prod = su_i * su_j;  // opposite signs: both slopes 0
  su_i = su_prod < 0 ? 0.0 : su_i;
  su_j = su_prod < 0 ? 0.0 : su_j;
  const double ti = trace_distance(ds, R.c, dt), tj = trace_distance(ds, L.c, dt);
  const double prho = (rhoi - rhoj) / ds, pp = (R.p - L.p) / ds, pu = (R.u - L.u) / ds;
  const double rl = rhoj + limited_slope(srho_j, prho) * tj;
  const double rr = rhoi - limited_slope(srho_i, prho) * ti;
  const double pl = L.p + limited_slope(sp_j, pp) * tj;
  const double pr = R.p - limited_slope(sp_i, pp) * ti;
  const double ul = L.u + limited_slope(su_j, pu) * tj;
  const double ur = R.u - limited_slope(su_i, pu) * ti;
  // Positive densities and pressures stay positive (a reconstructed value that is not is dropped).
  const double rl_ok = rl > 0 ? rl : L.rho, rr_ok = rr > 0 ? rr : R.rho;
  const double pl_ok = pl > 0 ? pl : (L.p <= 0 ? pl : L.p), pr_ok = pr > 0 ? pr : (R.p <= 0 ? pr : R.p);
  L.rho = cmin >= converging ? rl_ok : L.rho;
  R.rho = cmin >= converging ? rr_ok : R.rho;
  L.p = cmin >= converging ? pl_ok : L.p;
  R.p = cmin >= converging ? pr_ok : R.p;
  L.u = cmin >= converging ? ul : L.u;
  R.u = cmin >= converging ? ur : R.u;
  f.L = L;
  f.R = R;
  return f;
}

/// The second half of a GSPH pair: V^2 interpolation (docs/physics.md section 4.2) and the rates from
/// the interface solution st (P*, u*). I: the interpolation (a template argument so that the
/// vectorised loop has no switch).
template <int D, class K, Interpolation I, class Side>
[[gnu::always_inline]] inline GsphPairRates<D> gsph_rates(const Side si, const Side sj, const Vec<D> r,
                                                        const GsphInterface f, const riemann::Star st) {
  GsphPairRates<D> out;
  const double hi = si.h, hj = sj.h, ds = f.ds;
  const double rhoi = si.rho, rhoj = sj.rho, Vi = 1.0 / rhoi, Vj = 1.0 / rhoj;
  double v2i, v2j;
  if constexpr (I == Interpolation::kPoint) {
    v2i = v2_point(rhoi);
    v2j = v2_point(rhoj);
  } else if constexpr (I == Interpolation::kCubic) {
    const double dVa = -f.srho_j * Vj * Vj, dVb = -f.srho_i * Vi * Vi;
    v2i = v2_cubic(Vj, Vi, dVa, dVb, ds, K::kMomentScale * hi);
    v2j = v2_cubic(Vj, Vi, dVa, dVb, ds, K::kMomentScale * hj);  // equals v2i where h_j == h_i
  } else {
    v2i = v2_linear(Vi, Vj, ds, K::kMomentScale * hi);
    v2j = v2_linear(Vi, Vj, ds, K::kMomentScale * hj);  // equals v2i where h_j == h_i
  }
  const double Q = st.p * (v2i * f.gwi + v2j * f.gwj);
  double w = 0;
  for (int k = 0; k < D; ++k) {
    out.a_i[k] = -(sj.m * Q * r[k]);
    out.a_j[k] = si.m * Q * r[k];
    w += (si.v[k] - sj.v[k]) * r[k];
  }
  out.s_i = sj.m * Q * st.u * ds;
  out.s_j = -(si.m * Q * st.u * ds);
  out.vsig = si.c + sj.c - 3.0 * min_v(0.0, w / ds);
  out.pstar = st.p;
  out.ustar = st.u;
  out.active = true;
  return out;
}

/// One GSPH pair (Inutsuka 2002; seed eqs. 8-9; docs/physics.md section 4, Godunov SPH): i is the right
/// state, j the left, r = x_i - x_j (m) with r2 = |r|^2 (m^2) > 0; dt is the step (s) of the half-step tracing.
/// A pure function of its arguments: swapping i and j with r -> -r gives the swapped result.
/// K: the kernel family (sph/gsph_kernel.hpp). The composition of gsph_interface(), the pair's
/// Riemann solve (PairSolver) and gsph_rates(), which the vectorised loop (sph/gsph_block.hpp) runs
/// as separate passes over a particle's pairs.
template <int D, class K = GaussianGsphKernel<D>>
[[gnu::always_inline]] inline GsphPairRates<D> gsph_pair(const GsphSide<D>& si, const GsphSide<D>& sj, const Vec<D>& r, double r2,
                                  double dt, const GsphOptions& opt) {
  const double gwi = K::force_dw_over_r(r2, si.h);
  const double gwj = sj.h == si.h ? gwi : K::force_dw_over_r(r2, sj.h);
  if (gwi == 0.0 && gwj == 0.0) return GsphPairRates<D>{};  // outside both force kernels
  const GsphInterface f =
      gsph_interface<D, K>(si, sj, r, r2, gwi, gwj, dt, opt, opt.needs_gradients(), opt.order >= 2);
  const riemann::Star st = opt.solver.solve(f.L, f.R, sj.gamma, si.gamma, si.tillotson || sj.tillotson);
  switch (opt.interpolation) {
    case Interpolation::kPoint: return gsph_rates<D, K, Interpolation::kPoint>(si, sj, r, f, st);
    case Interpolation::kCubic: return gsph_rates<D, K, Interpolation::kCubic>(si, sj, r, f, st);
    case Interpolation::kLinear: break;
  }
  return gsph_rates<D, K, Interpolation::kLinear>(si, sj, r, f, st);
}

}  // namespace qdstar::sph
