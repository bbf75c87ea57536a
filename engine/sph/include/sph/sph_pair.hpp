// qdstar engine: the standard SPH pair (seed eqs. 3, 4, 7; docs/physics.md section 5, standard SPH) as
// small pure functions: the Monaghan (1992) viscosity and the symmetrised pair factor. The loops are in
// sph/sph_force.hpp.
#pragma once
#include <cmath>

#include "core/particles.hpp"
#include "sph/kernel.hpp"
#include "sph/vec.hpp"

namespace qdstar::sph {

struct SphOptions {
  double alpha = 1.0, beta = 2.0;  ///< Monaghan (1992) viscosity coefficients (seed eq. 7), dimensionless
};

/// Monaghan viscosity Pi_ij (seed eq. 7), m^5/(kg s^2): mu = h (v_ij . x_ij)/(x_ij^2 + 0.01 h^2) for
/// approaching pairs (vr = v_ij . x_ij < 0, m^2/s); h, c, rho are the pair means (m, m/s, kg/m^3).
inline double monaghan_pi(double vr, double r2, double h, double c, double rho, const SphOptions& o) {
  if (vr >= 0) return 0.0;
  const double mu = h * vr / (r2 + 0.01 * h * h);
  return (-o.alpha * c * mu + o.beta * mu * mu) / rho;
}

/// One particle of a standard SPH pair: what the pair factor reads of it.
template <int D>
struct SphSide {
  Vec<D> v{};        ///< velocity, m/s
  double rho = 0;    ///< density, kg/m^3
  double p = 0;      ///< pressure, Pa
  double c = 0;      ///< sound speed, m/s
  double h = 0;      ///< smoothing length, m
};

/// The pair's scalars (docs/physics.md section 5, standard SPH): a_i = -sum_j m_j F gw r and
/// du_i = 1/2 sum_j m_j F (xdot*_i - xdot*_j) . gw r, with r = x_i - x_j.
struct SphPairTerms {
  double gw = 0;        ///< symmetrised (1/r) dW/dr of the Wendland C2 kernel, m^-(d+2); 0: outside both
                        ///< kernels, and nothing below is set
  double F = 0;         ///< P_i/rho_i^2 + P_j/rho_j^2 + Pi_ij, m^5/(kg s^2)
  double w = 0;         ///< (v_i - v_j) . e, m/s
};

/// Standard SPH pair with the symmetrised Wendland C2 gradient and the Monaghan viscosity
/// (seed eqs. 3, 4, 7): r = x_i - x_j (m), r2 = |r|^2 > 0 (m^2).
template <int D>
inline SphPairTerms sph_pair(const SphSide<D>& si, const SphSide<D>& sj, const Vec<D>& r, double r2,
                             const SphOptions& opt) {
  using K = WendlandC2Kernel<D>;
  SphPairTerms t;
  t.gw = 0.5 * (K::dw_over_r(r2, si.h) + K::dw_over_r(r2, sj.h));
  if (t.gw == 0.0) return t;
  double vr = 0;
  for (int k = 0; k < D; ++k) vr += (si.v[k] - sj.v[k]) * r[k];
  t.w = vr / std::sqrt(r2);
  const double pi = monaghan_pi(vr, r2, 0.5 * (si.h + sj.h), 0.5 * (si.c + sj.c), 0.5 * (si.rho + sj.rho), opt);
  t.F = si.p / (si.rho * si.rho) + sj.p / (sj.rho * sj.rho) + pi;
  return t;
}

}  // namespace qdstar::sph
