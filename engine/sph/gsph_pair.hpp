// qdstar engine: the Godunov SPH pair interaction as small pure functions (Inutsuka 2002;
// seed eqs. 8-9; physics.md section 1). The loops over particles live in hydro.hpp.
//
// Pair geometry: e = (x_i - x_j)/|x_i - x_j|, s runs along e, so j sits on the left (smaller s) and
// i on the right; ds = |x_i - x_j| (m). V = 1/rho is the specific volume (m^3/kg).
#pragma once
#include <algorithm>
#include <cmath>

namespace qdstar::sph {

/// V_ij^2 for the point ("delta") interpolation: 1/rho^2 of the particle whose h is used.
inline double v2_point(double rho_own) { return 1.0 / (rho_own * rho_own); }

/// V_ij^2(h) for linear interpolation of V between the pair (Inutsuka 2002 eq. 64 form):
/// C = (V_i - V_j)/ds, D = (V_i + V_j)/2, V^2 = h^2 C^2 / 4 + D^2.
inline double v2_linear(double Vi, double Vj, double ds, double h) {
  const double C = (Vi - Vj) / ds;
  const double Dm = 0.5 * (Vi + Vj);
  return 0.25 * h * h * C * C + Dm * Dm;
}

/// V_ij^2(h) for cubic (Hermite) interpolation using dV/ds at both ends: particle a = j at -ds/2,
/// b = i at +ds/2; dVa, dVb are dV/ds (s along e). Gaussian moments <s^2> = h^2/4,
/// <s^4> = 3 h^4/16, <s^6> = 15 h^6/64 (physics.md section 1).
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

/// Monotonicity-constrained slope along the pair (MUSCL type): the particle's own slope dq/ds is
/// kept only if it has the sign of the pair difference (q_i - q_j)/ds, and limited to twice it, so
/// that a value reconstructed half-way lies between q_j and q_i (no new extrema).
inline double limited_slope(double own, double pair) {
  if (own * pair <= 0.0) return 0.0;
  return own > 0 ? std::min(own, 2.0 * pair) : std::max(own, 2.0 * pair);
}

/// Half-step characteristic tracing distance (ds/2 - c dt/2), never negative (physics.md section 1).
inline double trace_distance(double ds, double c, double dt) { return std::max(0.0, 0.5 * (ds - c * dt)); }

}  // namespace qdstar::sph
