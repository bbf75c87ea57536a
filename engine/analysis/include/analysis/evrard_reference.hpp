// qdstar engine: a one-dimensional reference for the Evrard (1988) collapse (docs/physics.md section 10b,
// "Evrard collapse").
// G = M = R = 1, rho = 1/(2 pi r) for r < 1 (M(r) = r^2), u = 0.05, gamma = 5/3, at rest. The flow
// stays spherical, so a Lagrangian shell code with many shells is the reference that the 3D runs are
// measured against (as the 1D PPM runs of Steinmetz & Mueller 1993 are in the literature):
//  - N equal-mass shells, interface radii r_j (j = 0..N, r_0 = 0 fixed), velocities at interfaces,
//    density, pressure and u at shell centres (staggered mesh, Richtmyer & Morton 1967, ch. 12).
//  - dv_j/dt = -4 pi r_j^2 (P + q)_{j+1/2} - (P + q)_{j-1/2}) / dm_j - G M_j / r_j^2, M_j the mass
//    inside r_j (exact for spherical shells), dm_j the interface mass (mean of the two shells).
//  - du/dt = -(P + q) dV/dt / dm (compatible: the pressure work the momentum equation does), with P
//    the time-centred mean of its old and predicted values.
//  - q = rho (c_2 dv^2 - c_1 c dv) where the shell compresses (dv = v_out - v_in < 0), c_2 = 2, c_1 = 0.3
//    (von Neumann & Richtmyer 1950 with a linear term).
//  - Leapfrog (kick-drift-kick) with dt = 0.2 min(dr / (c + |dv|)) and <= 0.05 sqrt(r/|a|).
// Energies: kinetic sum dm_j v_j^2 / 2, thermal sum dm u, potential -sum G M_j dm_j / r_j (a shell
// of the outer surface carries half a shell). The energy error is reported, not hidden.
#pragma once
#include <vector>

namespace qdstar::analysis {

struct EvrardProfile {
  double t = 0;
  std::vector<double> r;    ///< shell centres (mean of its interface radii)
  std::vector<double> rho;  ///< shell density
  std::vector<double> v;    ///< radial velocity at the shell centre (mean of its interfaces)
  std::vector<double> p;    ///< pressure (without q)
  std::vector<double> u;    ///< specific internal energy
  /// Linear interpolation in r of field f (one of the vectors above) at radius x; the innermost or
  /// outermost value outside the shells.
  double at(const std::vector<double>& f, double x) const;
};

struct EvrardEnergy {
  double t = 0, kinetic = 0, thermal = 0, potential = 0;
  double total() const { return kinetic + thermal + potential; }
};

struct EvrardReference {
  std::vector<EvrardProfile> profiles;  ///< at the requested times, in order
  std::vector<EvrardEnergy> energy;     ///< every sample_dt
  double energy_relative_error = 0;     ///< max |E(t) - E(0)| / |E(0)|
};

/// Integrates the collapse with `shells` shells to the last of `profile_times` (or t_end, whichever is
/// later), recording profiles at profile_times and energies every sample_dt. shells in [50, 1e5].
/// Throws InvalidInput for bad arguments.
EvrardReference evrard_reference(int shells, const std::vector<double>& profile_times, double t_end,
                                 double sample_dt = 0.05);

}  // namespace qdstar::analysis
