// qdstar engine: what a stored Q_D* curve is compared with (docs/physics.md section 10b, "Q_D* search"):
// the gravity-regime fit of Benz & Asphaug (1999) eq. 6 to the measured points, and the reference
// laws (BA99 basalt, Leinhardt & Stewart 2012) sampled in radius for a plot. SI in and out.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

namespace qdstar::analysis {

/// Q_D* = B rho0 (R / 1 cm)^b fitted by least squares in log-log (the strength term needs a strength
/// model: strengthless runs have none).
struct Ba99GravityFit {
  bool valid = false;           ///< at least two distinct radii
  double B = 0;                 ///< coefficient, (J/kg) / (kg/m^3)
  double b = 0;                 ///< exponent, dimensionless
  double rho0 = 0;              ///< the density the coefficient multiplies, kg/m^3
  double rms_log_residual = 0;  ///< rms of ln Q_D* - ln fit, dimensionless
  double b_uncertainty = 0;     ///< 1-sigma of b (NaN with two points)
  std::size_t points = 0;
};

/// The fit of Q_D* (J/kg) against target radius (m) at density rho0 (kg/m^3).
Ba99GravityFit ba99_gravity_fit(const std::vector<double>& radius, const std::vector<double>& qdstar, double rho0);

/// How converged stored points are: for each point i, the index of the point of the same target
/// (radius within the relative tolerance rel_tol, the same `group`, e.g. the impactor material) with
/// the most particles below particles[i] (the last such in the given order), or -1 where none is
/// stored. Q_D*_i / Q_D*_j - 1 is then the change from the next-lower resolution (docs/benchmarks.md,
/// "Resolution study").
std::vector<long> next_lower_resolution(const std::vector<double>& radius, const std::vector<long long>& particles,
                                        const std::vector<std::string>& group, double rel_tol = 1e-6);

/// A reference law sampled for a plot: Q_D* (J/kg; NaN where the law has no value) at target radii (m).
struct ReferenceLaw {
  std::string label;  ///< e.g. "BA99 basalt, 3 km/s"
  std::string style;  ///< "ba99" or "ls12"
  std::vector<double> target_radius, qdstar;
};

/// BA99 basalt at 3 and 5 km/s (rho 2700 kg/m^3), and LS12 (strengthless c* = 1.9, small bodies
/// c* = 5) for a target of density rho (kg/m^3; skipped when <= 0) hit at `speed` (m/s) and
/// `angle_degrees` by an impactor of the same density; 20 samples per decade from 1 cm to r_top (m).
std::vector<ReferenceLaw> reference_laws(double rho, double speed, double angle_degrees, double r_top);

}  // namespace qdstar::analysis
