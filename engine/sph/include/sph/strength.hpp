// qdstar engine: elastic-perfectly plastic strength (docs/physics.md section 10c; Libersky & Petschek
// 1991, Benz & Asphaug 1994) as small pure functions of one particle's state: Hooke's law with the
// Jaumann rate, the second invariant, the von Mises yield stress with thermal softening, its radial
// return, and the longitudinal sound speed. The loops are in sph/sph_force.hpp (the pair terms) and
// sim/simulation.hpp (the update).
//
// A run of dimension D < 3 is the 3D solid under plane strain (D = 2) or uniaxial strain (D = 1):
// S holds the in-plane D x D block of the 3D deviator, whose out-of-plane diagonal follows from its
// zero trace (D = 2: S_zz = -(S_xx + S_yy); D = 1: S_yy = S_zz = -S_xx / 2) and evolves consistently
// (the rate's trace part is tr(eps)/3, not tr(eps)/D). A 1D bar then carries the longitudinal modulus
// K + 4 mu / 3, as a 3D rod under uniaxial strain does.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>

#include "eos/eos.hpp"

namespace qdstar::sph {

template <int D>
using Tensor = std::array<std::array<double, D>, D>;

/// dS/dt = 2 mu (eps - tr(eps)/3 I) + S R^T + R S (Hooke's law with the Jaumann rate; Libersky &
/// Petschek 1991, Benz & Asphaug 1994), Pa/s, with
/// eps = (G + G^T)/2, R = (G - G^T)/2, G[k][l] = d v_k / d x_l (1/s); S in Pa, mu in Pa.
template <int D>
inline Tensor<D> stress_rate(const Tensor<D>& S, const Tensor<D>& G, double mu) {
  double tr = 0;
  for (int k = 0; k < D; ++k) tr += G[k][k];
  Tensor<D> out{};
  for (int a = 0; a < D; ++a)
    for (int b = 0; b < D; ++b) {
      const double eps = 0.5 * (G[a][b] + G[b][a]);
      double rot = 0;  // S_ac R_bc + S_bc R_ac
      for (int c = 0; c < D; ++c) rot += S[a][c] * 0.5 * (G[b][c] - G[c][b]) + S[b][c] * 0.5 * (G[a][c] - G[c][a]);
      out[a][b] = 2.0 * mu * (eps - (a == b ? tr / 3.0 : 0.0)) + rot;
    }
  return out;
}

/// J2 = S:S / 2 of the 3D deviator whose in-plane block is S (with its out-of-plane diagonal), Pa^2.
template <int D>
inline double second_invariant(const Tensor<D>& S) {
  double ss = 0, tr = 0;
  for (int a = 0; a < D; ++a) {
    tr += S[a][a];
    for (int b = 0; b < D; ++b) ss += S[a][b] * S[a][b];
  }
  if constexpr (D < 3) ss += tr * tr / (3 - D);
  return 0.5 * ss;
}

/// The von Mises yield stress with thermal softening, Pa: Y0 (1 - u / u_melt) below the melt energy,
/// 0 above (Benz & Asphaug 1994); u in J/kg (u < 0, a cold-floor dip, counts as 0).
inline double yield_stress(double y0, double u, double u_melt) {
  if (!(u_melt > 0)) return y0;
  return y0 * std::clamp(1.0 - u / u_melt, 0.0, 1.0);
}

/// The radial return onto the von Mises surface sqrt(3 J2) <= Y (Wilkins 1964): the factor that
/// scales S, min(1, Y / sqrt(3 J2)) (1 for S = 0).
inline double von_mises_factor(double j2, double y) {
  const double s = std::sqrt(3.0 * j2);
  return s > y ? y / s : 1.0;
}

/// Longitudinal (P-wave) sound speed squared of a solid, m^2/s^2: the EOS's bulk c^2 plus 4 mu / (3 rho)
/// (mu in Pa, rho in kg/m^3): the signal speed of the time step and the viscosity.
inline double longitudinal_c2(double c2, double mu, double rho) { return c2 + 4.0 * mu / (3.0 * rho); }

/// The stress part of a pair's acceleration of particle i, m/s^2 per kg of neighbour mass:
/// (T_i + T_j) . gw r with T = S / rho^2 (Pa m^6/kg^2) and gw r = grad_i W_ij (m^-(d+1)); the
/// pressure part, -(P_i/rho_i^2 + P_j/rho_j^2) gw r, is sph_pair_terms' F. Antisymmetric in i, j.
template <int D>
inline std::array<double, D> stress_pair_accel(const Tensor<D>& Ti, const Tensor<D>& Tj, const std::array<double, D>& gwr) {
  std::array<double, D> a{};
  for (int k = 0; k < D; ++k)
    for (int l = 0; l < D; ++l) a[k] += (Ti[k][l] + Tj[k][l]) * gwr[l];
  return a;
}

/// The stress part of a pair's du_i/dt, J/(kg s) per kg of neighbour mass: -T_i : (w (x) gw r) with w
/// the pair's time-centred relative velocity xdot*_i - xdot*_j (m/s). With stress_pair_accel it
/// conserves the pair's energy exactly, as the pressure terms do (docs/physics.md section 10c).
template <int D>
inline double stress_pair_work(const Tensor<D>& Ti, const std::array<double, D>& w, const std::array<double, D>& gwr) {
  double e = 0;
  for (int k = 0; k < D; ++k)
    for (int l = 0; l < D; ++l) e -= Ti[k][l] * w[k] * gwr[l];
  return e;
}

/// M^-1 of a D x D matrix (D <= 3) into `inv`; false where M is singular or nearly so (|det M| below
/// 1e-6 of the product of its diagonal's magnitudes, or not finite).
template <int D>
inline bool invert(const Tensor<D>& M, Tensor<D>& inv) {
  double diag = 1;
  for (int k = 0; k < D; ++k) diag *= std::abs(M[k][k]);
  double det;
  if constexpr (D == 1) {
    det = M[0][0];
    inv[0][0] = 1.0 / det;
  } else if constexpr (D == 2) {
    det = M[0][0] * M[1][1] - M[0][1] * M[1][0];
    inv = {{{M[1][1] / det, -M[0][1] / det}, {-M[1][0] / det, M[0][0] / det}}};
  } else {
    const auto c = [&](int a, int b) {  // cofactor of entry (a, b)
      const int a1 = (a + 1) % 3, a2 = (a + 2) % 3, b1 = (b + 1) % 3, b2 = (b + 2) % 3;
      return M[a1][b1] * M[a2][b2] - M[a1][b2] * M[a2][b1];
    };
    det = M[0][0] * c(0, 0) + M[0][1] * c(0, 1) + M[0][2] * c(0, 2);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) inv[b][a] = c(a, b) / det;
  }
  return std::isfinite(det) && std::abs(det) > 1e-6 * diag && diag > 0;
}

/// The velocity gradient with the kernel-gradient correction (Randles & Libersky 1996; Bonet & Lok
/// 1999), 1/s: from the raw sums G_raw[k][l] = sum_j V_j (v_j - v_i)_k (grad_i W_ij)_l and
/// M[l][m] = sum_j V_j (grad_i W_ij)_l (x_j - x_i)_m (V_j = m_j / rho_j, m^3), G[k] = M^-1 G_raw[k]:
/// exact for a linear velocity field, where the raw sum is off by the kernel sums' error (on a 2D
/// lattice at h = 1.45 spacings the shear wave's period is +2.1% with the raw sum, +1.6% with this, at
/// 40 particles a wavelength). Where M cannot be inverted (a particle with few neighbours) the raw sum
/// is returned.
template <int D>
inline Tensor<D> corrected_gradient(const Tensor<D>& G_raw, const Tensor<D>& M) {
  Tensor<D> inv{};
  if (!invert<D>(M, inv)) return G_raw;
  Tensor<D> G{};
  for (int k = 0; k < D; ++k)
    for (int m = 0; m < D; ++m)
      for (int l = 0; l < D; ++l) G[k][m] += G_raw[k][l] * inv[m][l];
  return G;
}

/// One particle's stress over a step dt (s): S + dt dS/dt (stress_rate with its velocity gradient G,
/// 1/s), then the radial return onto the von Mises surface of the yield stress at its specific energy
/// u (J/kg). A material without shear modulus keeps S (0).
template <int D>
inline Tensor<D> advanced_stress(const Tensor<D>& S, const Tensor<D>& G, const eos::StrengthParams& sp, double u, double dt) {
  if (!(sp.shear_modulus > 0)) return S;
  const Tensor<D> dS = stress_rate<D>(S, G, sp.shear_modulus);
  Tensor<D> out;
  for (int k = 0; k < D; ++k)
    for (int l = 0; l < D; ++l) out[k][l] = S[k][l] + dt * dS[k][l];
  const double f = von_mises_factor(second_invariant<D>(out), yield_stress(sp.yield_strength, u, sp.melt_energy));
  for (auto& row : out)
    for (double& x : row) x *= f;
  return out;
}

}  // namespace qdstar::sph
