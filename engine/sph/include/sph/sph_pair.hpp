// qdstar engine: the standard SPH pair (seed eqs. 3, 4, 7; docs/physics.md section 5, standard SPH) as
// small pure functions: the Monaghan (1992) viscosity with a per-particle alpha, the artificial
// conductivity (Price 2008), the symmetrised pair factor and the viscosity switch (Morris & Monaghan
// 1997). The loops are in sph/sph_force.hpp.
#pragma once
#include <algorithm>
#include <cmath>

#include "core/particles.hpp"
#include "sph/kernel.hpp"
#include "sph/vec.hpp"

namespace qdstar::sph {

/// Options of standard SPH (docs/physics.md section 5). The switch is on where alpha_min < alpha;
/// alpha_min = alpha and alpha_u = 0 give the constant-alpha Monaghan scheme without conductivity.
struct SphOptions {
  double alpha = 1.0;      ///< Monaghan (1992) viscosity alpha (seed eq. 7); with the switch its ceiling, dimensionless
  double beta = 2.0;       ///< Monaghan (1992) viscosity beta, dimensionless
  double alpha_min = 0.5;  ///< floor of the switched alpha (Morris & Monaghan 1997), dimensionless, <= alpha
  double decay = 0.1;      ///< sigma in the decay time tau = h / (sigma c) of the switch, dimensionless
  double alpha_u = 0.1;    ///< artificial conductivity coefficient (Price 2008), dimensionless; 0 = none
  /// The pressure work in du_i: false, P_i/rho_i^2 of particle i alone (Monaghan 1992 eq. 2.24, the
  /// adiabatic form); true, half of P_i/rho_i^2 + P_j/rho_j^2 (seed eq. 4, the old default).
  bool symmetric_work = false;
  /// Elastic-perfectly plastic strength (sph/strength.hpp; docs/physics.md section 10c): the pair
  /// forces and work of each particle's deviatoric stress S, and its velocity gradient for dS/dt.
  bool strength = false;
  bool switched() const { return alpha_min < alpha; }
};

/// Monaghan viscosity Pi_ij (seed eq. 7), m^5/(kg s^2): mu = h (v_ij . x_ij)/(x_ij^2 + 0.01 h^2) for
/// approaching pairs (vr = v_ij . x_ij < 0, m^2/s); h, c, rho are the pair means (m, m/s, kg/m^3),
/// alpha the pair's mean viscosity alpha.
/// A select, not a branch, so that the vectorised pair passes (sph/sph_block.cpp) can call it.
inline double monaghan_pi(double vr, double r2, double h, double c, double rho, double alpha, double beta) {
  const double mu = h * vr / (r2 + 0.01 * h * h);
  const double pi = (-alpha * c * mu + beta * mu * mu) / rho;
  return vr < 0 ? pi : 0.0;
}

/// Artificial conductivity of one pair (Price 2008 eq. 28), J/(kg s) per kg of neighbour mass, i.e.
/// m_j times this is particle i's share: alpha_u v_u (u_i - u_j) (dW/dr) / rhobar. dwdr = (dW/dr)_ij
/// <= 0 (m^-(d+1)); vsig_u the pair's signal speed (m/s); rhobar the mean density (kg/m^3). It is
/// antisymmetric in i, j, so the pair's two shares cancel (energy is conserved), and 0 for u_i = u_j.
inline double conductivity(double alpha_u, double vsig_u, double ui, double uj, double dwdr, double rhobar) {
  return alpha_u * vsig_u * (ui - uj) * dwdr / rhobar;
}

/// Signal speed of the conductivity, m/s: sqrt(|P_i - P_j| / rhobar) (Price 2008 eq. 28), which acts
/// where the pressure is not yet smooth (a contact discontinuity's blip); with self-gravity, where a
/// pressure gradient holds a body up, |v_ij . e_ij| instead (Wadsley et al. 2008; Price et al. 2018).
inline double conductivity_signal(double pi, double pj, double rhobar, double w, bool gravity) {
  return gravity ? std::abs(w) : std::sqrt(std::abs(pi - pj) / rhobar);
}

/// The Morris & Monaghan (1997) switch over one step dt (s), solved exactly for frozen coefficients:
/// d alpha/dt = -(alpha - alpha_min)/tau + max(-div v, 0) (alpha_max - alpha), tau = h/(sigma c)
/// (the source's (alpha_max - alpha) factor as in Rosswog et al. 2000). div_v in 1/s, h in m, c in
/// m/s. dt = 0 returns alpha unchanged.
inline double switch_alpha(double alpha, double div_v, double h, double c, double dt, const SphOptions& o) {
  const double inv_tau = o.decay * c / h, s = std::max(-div_v, 0.0), k = inv_tau + s;
  if (!(k > 0) || dt <= 0) return alpha;
  const double eq = (o.alpha_min * inv_tau + s * o.alpha) / k;  // the alpha the switch relaxes to
  return eq + (alpha - eq) * std::exp(-k * dt);
}

/// One particle of a standard SPH pair: what the pair factor reads of it.
template <int D>
struct SphSide {
  Vec<D> v{};        ///< velocity, m/s
  double rho = 0;    ///< density, kg/m^3
  double p = 0;      ///< pressure, Pa
  double c = 0;      ///< sound speed, m/s
  double h = 0;      ///< smoothing length, m
  double alpha = 1;  ///< viscosity alpha, dimensionless
};

/// The pair's scalars (docs/physics.md section 5, standard SPH): a_i = -sum_j m_j F gw r and the work
/// part of du_i = sum_j m_j Fu (xdot*_i - xdot*_j) . gw r, with r = x_i - x_j.
struct SphPairTerms {
  double gw = 0;        ///< symmetrised (1/r) dW/dr of the Wendland C2 kernel, m^-(d+2); 0: outside both
                        ///< kernels, and nothing below is set
  double F = 0;         ///< P_i/rho_i^2 + P_j/rho_j^2 + Pi_ij, m^5/(kg s^2)
  double w = 0;         ///< (v_i - v_j) . e, m/s
  double vgw = 0;       ///< (v_i - v_j) . gradW_ij, m^-d s^-1 (div v_i = -sum_j m_j vgw / rho_i)
  double Fu = 0;        ///< the factor of du_i: F/2 (symmetric work) or P_i/rho_i^2 + Pi_ij/2, m^5/(kg s^2)
  double Fu_j = 0;      ///< the same for du_j (the pair seen from j): F/2 or P_j/rho_j^2 + Pi_ij/2, m^5/(kg s^2)
};

/// The symmetrised Wendland C2 gradient factor of a pair, (1/r) dW/dr averaged over h_i and h_j,
/// m^-(d+2) (0 outside both kernels): r2 = |x_i - x_j|^2 (m^2), h in m.
template <int D>
inline double sph_pair_gw(double r2, double hi, double hj) {
  using K = WendlandC2Kernel<D>;
  return 0.5 * (K::dw_over_r(r2, hi) + K::dw_over_r(r2, hj));
}

/// The pair's terms for a given gradient factor gw = sph_pair_gw() (no branch: the vectorised
/// passes of sph/sph_block.cpp call it for every pair they hold).
template <int D>
inline SphPairTerms sph_pair_terms(const SphSide<D>& si, const SphSide<D>& sj, const Vec<D>& r, double r2, double gw,
                                   const SphOptions& opt) {
  SphPairTerms t;
  t.gw = gw;
  double vr = 0;
  for (int k = 0; k < D; ++k) vr += (si.v[k] - sj.v[k]) * r[k];
  t.w = vr / std::sqrt(r2);
  t.vgw = vr * t.gw;
  const double pi = monaghan_pi(vr, r2, 0.5 * (si.h + sj.h), 0.5 * (si.c + sj.c), 0.5 * (si.rho + sj.rho),
                                0.5 * (si.alpha + sj.alpha), opt.beta);
  const double ai = si.p / (si.rho * si.rho), aj = sj.p / (sj.rho * sj.rho);
  t.F = ai + aj + pi;
  t.Fu = opt.symmetric_work ? 0.5 * t.F : ai + 0.5 * pi;
  t.Fu_j = opt.symmetric_work ? 0.5 * t.F : aj + 0.5 * pi;
  return t;
}

/// Standard SPH pair with the symmetrised Wendland C2 gradient and the Monaghan viscosity
/// (seed eqs. 3, 4, 7): r = x_i - x_j (m), r2 = |r|^2 > 0 (m^2).
template <int D>
inline SphPairTerms sph_pair(const SphSide<D>& si, const SphSide<D>& sj, const Vec<D>& r, double r2,
                             const SphOptions& opt) {
  const double gw = sph_pair_gw<D>(r2, si.h, sj.h);
  if (gw == 0.0) return SphPairTerms{};
  return sph_pair_terms<D>(si, sj, r, r2, gw, opt);
}

}  // namespace qdstar::sph
