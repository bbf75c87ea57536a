// qdstar engine: the shock Hugoniot of any material of the EOS module (used to verify the EOS and
// to set up impact problems). Units: rho kg/m^3, u J/kg, p Pa, speeds m/s.
#pragma once
#include "eos/eos.hpp"

namespace qdstar::eos {

/// The shocked state behind a steady plane shock running into material at rest (SI).
struct HugoniotState {
  double rho = 0;             ///< post-shock density, kg/m^3
  double u = 0;               ///< post-shock specific internal energy, J/kg
  double p = 0;               ///< post-shock pressure from the material's EOS (evaluate), Pa
  double shock_speed = 0;     ///< U_s, shock speed relative to the unshocked material, m/s
  double particle_speed = 0;  ///< u_p, post-shock material speed, m/s (the input)
};

/// Solves the Rankine-Hugoniot jump conditions for a shock into material at rest at (rho0, u0):
///   mass      rho0 U_s = rho1 (U_s - u_p)
///   momentum  P1 - P0 = rho0 U_s u_p
///   energy    u1 - u0 = (P1 + P0)/2 (1/rho0 - 1/rho1)
/// with P0 = evaluate(mat, rho0, u0).p and P1 = evaluate(mat, rho1, u1).p. For a trial rho1 the first
/// three give U_s, P1 and u1 explicitly; a bracketed root find (false position with the Illinois
/// modification, bisection whenever it stalls) on rho1 in (rho0, 1e4 rho0) makes the EOS pressure
/// match P1, to 1e-13 of the pressure jump P1 - P0 (or to round-off). The first root above rho0 is returned.
/// rho0 here is the initial density (it need not equal the material's reference density).
/// Throws qdstar::InvalidInput for rho0 <= 0, u0 < 0, u_p <= 0 or a non-finite argument, and
/// qdstar::NumericalFailure if no root is bracketed (an EOS that never stiffens).
HugoniotState tillotson_hugoniot(const Material& mat, double rho0, double u0, double particle_speed);

}  // namespace qdstar::eos
