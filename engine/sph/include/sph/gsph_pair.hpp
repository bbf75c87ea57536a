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
inline double v2_point(double rho_own) { return 1.0 / (rho_own * rho_own); }

/// V_ij^2(h) for linear interpolation of V between the pair (Inutsuka 2002 eq. 64 form):
/// C = (V_i - V_j)/ds, D = (V_i + V_j)/2, V^2 = h^2 C^2 / 4 + D^2. h here is the family's h_V
/// (sph/gsph_kernel.hpp): the smoothing length for the Gaussian.
inline double v2_linear(double Vi, double Vj, double ds, double h) {
  const double C = (Vi - Vj) / ds;
  const double Dm = 0.5 * (Vi + Vj);
  return 0.25 * h * h * C * C + Dm * Dm;
}

/// V_ij^2(h) for cubic (Hermite) interpolation using dV/ds at both ends: particle a = j at -ds/2,
/// b = i at +ds/2; dVa, dVb are dV/ds (s along e). Gaussian moments <s^2> = h^2/4,
/// <s^4> = 3 h^4/16, <s^6> = 15 h^6/64 (docs/physics.md section 4.2, V^2 interpolation).
inline double v2_cubic(double Va, double Vb, double dVa, double dVb, double ds, double h) {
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
  return std::max(v2, 0.25 * Dm * Dm);
}

/// Monotonicity-constrained slope along the pair (MUSCL type; docs/physics.md section 4.3, Riemann states and
/// second-order reconstruction): the particle's own slope dq/ds is kept only if it has the sign of the pair
/// difference (q_i - q_j)/ds, and limited to twice it, so
/// that a value reconstructed half-way lies between q_j and q_i (no new extrema).
inline double limited_slope(double own, double pair) {
  if (own * pair <= 0.0) return 0.0;
  return own > 0 ? std::min(own, 2.0 * pair) : std::max(own, 2.0 * pair);
}

/// Half-step characteristic tracing distance (ds/2 - c dt/2), never negative (docs/physics.md section 4.3,
/// second-order reconstruction).
inline double trace_distance(double ds, double c, double dt) { return std::max(0.0, 0.5 * (ds - c * dt)); }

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

/// One GSPH pair (Inutsuka 2002; seed eqs. 8-9; docs/physics.md section 4, Godunov SPH): i is the right
/// state, j the left, r = x_i - x_j (m) with r2 = |r|^2 (m^2) > 0; dt is the step (s) of the half-step tracing.
/// A pure function of its arguments: swapping i and j with r -> -r gives the swapped result.
/// K: the kernel family (sph/gsph_kernel.hpp). Always inlined into the pair loop (the states are
/// gathered there; a call would spill them).
template <int D, class K = GaussianGsphKernel<D>>
[[gnu::always_inline]] inline GsphPairRates<D> gsph_pair(const GsphSide<D>& si, const GsphSide<D>& sj, const Vec<D>& r, double r2,
                                  double dt, const GsphOptions& opt) {
  GsphPairRates<D> out;
  const double hi = si.h, hj = sj.h;
  const double gwi = K::force_dw_over_r(r2, hi);
  const double gwj = hj == hi ? gwi : K::force_dw_over_r(r2, hj);
  if (gwi == 0.0 && gwj == 0.0) return out;
  const bool second = opt.order >= 2;
  const bool cubic = opt.interpolation == Interpolation::kCubic;
  const double ds = std::sqrt(r2);
  Vec<D> e;
  for (int k = 0; k < D; ++k) e[k] = r[k] / ds;
  const double rhoi = si.rho, rhoj = sj.rho, Vi = 1.0 / rhoi, Vj = 1.0 / rhoj;
  double uj = 0, ui = 0;
  for (int k = 0; k < D; ++k) { uj += sj.v[k] * e[k]; ui += si.v[k] * e[k]; }
  // Left state = j, right state = i (s runs along e from j to i).
  riemann::State L{rhoj, uj, sj.p, sj.c};
  riemann::State R{rhoi, ui, si.p, si.c};
  double srho_i = 0, srho_j = 0;
  if (second || cubic)
    for (int k = 0; k < D; ++k) { srho_i += si.grad_rho[k] * e[k]; srho_j += sj.grad_rho[k] * e[k]; }
  if (second && std::min(L.c, R.c) >= opt.first_order_factor * (L.u - R.u)) {
    // MUSCL-type reconstruction at the interface, traced back half a step (docs/physics.md section 4.3,
    // second-order reconstruction).
    double sp_i = 0, sp_j = 0, su_i = 0, su_j = 0;
    for (int k = 0; k < D; ++k) {
      sp_i += si.grad_p[k] * e[k];
      sp_j += sj.grad_p[k] * e[k];
      for (int l = 0; l < D; ++l) {
        su_i += e[k] * si.grad_v[k][l] * e[l];
        su_j += e[k] * sj.grad_v[k][l] * e[l];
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
  const riemann::Star st = opt.solver.solve(L, R, sj.gamma, si.gamma, si.tillotson || sj.tillotson);
  double v2i, v2j;
  switch (opt.interpolation) {
    case Interpolation::kPoint:
      v2i = v2_point(rhoi);
      v2j = v2_point(rhoj);
      break;
    case Interpolation::kCubic: {
      const double dVa = -srho_j * Vj * Vj, dVb = -srho_i * Vi * Vi;
      v2i = v2_cubic(Vj, Vi, dVa, dVb, ds, K::kMomentScale * hi);
      v2j = hj == hi ? v2i : v2_cubic(Vj, Vi, dVa, dVb, ds, K::kMomentScale * hj);
      break;
    }
    case Interpolation::kLinear:
    default:
      v2i = v2_linear(Vi, Vj, ds, K::kMomentScale * hi);
      v2j = hj == hi ? v2i : v2_linear(Vi, Vj, ds, K::kMomentScale * hj);
      break;
  }
  const double Q = st.p * (v2i * gwi + v2j * gwj);
  double w = 0;
  for (int k = 0; k < D; ++k) {
    out.a_i[k] = -(sj.m * Q * r[k]);
    out.a_j[k] = si.m * Q * r[k];
    w += (si.v[k] - sj.v[k]) * r[k];
  }
  out.s_i = sj.m * Q * st.u * ds;
  out.s_j = -(si.m * Q * st.u * ds);
  out.vsig = si.c + sj.c - 3.0 * std::min(0.0, w / ds);
  out.pstar = st.p;
  out.ustar = st.u;
  out.active = true;
  return out;
}

}  // namespace qdstar::sph
