// qdstar: the typed result of a run, as plain data (standard library only). The engine fills it; the
// one JSON mapping (results/results_json.hpp) writes it as summary.json and reads it back. SI units
// unless a comment says otherwise (the ideal-gas test problems are dimensionless).
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace qdstar::results {

/// Particle-averaged L1 errors against an exact solution, in the units of each quantity.
struct L1Error {
  double density = 0, velocity = 0, pressure = 0;
  bool operator==(const L1Error&) const = default;
};

/// Wall time of the parts of a body scene, s.
struct PhaseSeconds {
  double settle = 0;    ///< settling (or finding in the cache) the bodies
  double hydro = 0;     ///< the hydro phase
  double gravity = 0;   ///< the gravity-only phase
  double analysis = 0;  ///< the remnant analysis
  bool operator==(const PhaseSeconds&) const = default;
};

/// Hydro scenes (shock tube, Noh, Sedov, Gresho, ...): what each compares against its exact solution.
struct HydroResult {
  double boundary_work = 0;                    ///< work done by moving boundaries, J
  double cold_floor_energy = 0;                ///< energy added by the cold-state floor, J
  std::int64_t neighbour_list_builds = 0;
  std::optional<double> l1_window_half_width;  ///< shock tube: half width of the L1 window, m
  std::optional<double> l1_window_radius;      ///< Noh: radius of the L1 window, m
  std::optional<double> shock_radius;          ///< Sedov: measured shock radius, m
  std::optional<double> shock_radius_exact;    ///< Noh, Sedov: exact shock radius, m
  std::optional<double> peak_density;          ///< Sedov: peak of the radial density profile, kg/m^3
  std::optional<double> peak_density_exact;    ///< Sedov: (gamma + 1)/(gamma - 1) rho0, kg/m^3
  bool operator==(const HydroResult&) const = default;
};

/// One sample of a collision's history (remnant analysis at time t).
struct CollisionSample {
  double t = 0;                              ///< s
  int phase = 1;                             ///< 1: hydro, 2: gravity only
  double largest_remnant_mass_fraction = 0;  ///< M_lr / M_t
  double second_remnant_mass_fraction = 0;   ///< M_2 / M_t
  double escaping_mass_fraction = 0;         ///< (M_tot - M_lr) / M_t
  double vaporised_mass_fraction = 0;        ///< of the total mass
  std::int64_t fragments = 0;                ///< friends-of-friends groups
  double kinetic_energy_fraction = 0;        ///< kinetic energy (centre-of-mass frame) / energy scale
  bool operator==(const CollisionSample&) const = default;
};

/// A collision's outcome (the remnants of its last analysis) and what it was run with.
struct CollisionOutcome {
  double largest_remnant_mass_fraction = 0;        ///< M_lr / M_t
  double largest_remnant_mass_fraction_total = 0;  ///< M_lr / (M_t + M_p)
  double second_remnant_mass_fraction = 0;         ///< M_2 / M_t
  double escaping_mass_fraction = 0;               ///< (M_tot - M_lr) / M_t
  double vaporised_mass_fraction = 0;              ///< at the end of the hydro phase
  std::int64_t fragments = 0;
  double specific_impact_energy = 0;               ///< Q = M_p v^2 / (2 M_t), J/kg
  double reduced_specific_impact_energy = 0;       ///< Q_R = mu v^2 / (2 M_tot), J/kg
  double target_mass = 0;                          ///< kg
  double impactor_mass = 0;                        ///< kg
  std::int64_t impactor_particles = 0;
  double impactor_radius = 0;                      ///< m
  bool largest_remnant_converged = false;          ///< M_lr steady in the gravity-only phase
  double cold_floor_energy_fraction = 0;           ///< cold-floor energy / energy scale
  // Reported under "metrics":
  double vaporised_mass_fraction_peak = 0;
  double hydro_end_time = 0;                       ///< s
  double peak_pressure = 0;                        ///< Pa
  double cold_floor_energy = 0;                    ///< J
  bool operator==(const CollisionOutcome&) const = default;
};

struct CollisionResult {
  std::vector<CollisionSample> history;
  std::optional<CollisionOutcome> outcome;  ///< absent when the run failed or was cancelled
  std::optional<PhaseSeconds> seconds;      ///< with the outcome
  bool operator==(const CollisionResult&) const = default;
};

/// One collision run of a Q_D* search. NaN where a trial's record lacks the value.
struct TrialRecord {
  double q = 0;                                    ///< specific impact energy, J/kg
  double q_r = 0;                                  ///< reduced specific impact energy, J/kg
  double largest_remnant_mass_fraction = 0;        ///< M_lr / M_t
  double largest_remnant_mass_fraction_total = 0;  ///< M_lr / M_tot
  double second_remnant_mass_fraction = 0;         ///< M_2 / M_t
  double impactor_particles = 0;                   ///< a count (NaN where unknown)
  bool ok = false;
  double wall_seconds = 0;                         ///< s
  double energy_relative_error = 0;
  bool operator==(const TrialRecord&) const = default;
};

/// The estimate a Q_D* search ends with.
struct SearchEstimate {
  bool resolution_limited = false;   ///< no whole-particle impactor was left where the next run should be
  double qdstar = 0;                 ///< Q_D*, J/kg
  double qdstar_uncertainty = 0;     ///< 1 sigma, J/kg
  double q_rd_star = 0;              ///< Q*_RD, J/kg
  double q_rd_star_uncertainty = 0;  ///< 1 sigma, J/kg
  double qdstar_log_fit = 0;         ///< Q_D* of the fit in log Q, J/kg
  double target_mass = 0;            ///< kg
  // Reported under "metrics":
  double ls12_qdstar_c1_9 = 0;       ///< Leinhardt & Stewart 2012, c* = 1.9, J/kg ("ls12_qdstar_c1.9")
  double ls12_qdstar_c5 = 0;         ///< c* = 5, J/kg
  std::int64_t runs = 0;
  bool operator==(const SearchEstimate&) const = default;
};

struct SearchResult {
  std::vector<TrialRecord> runs;
  std::optional<SearchEstimate> estimate;  ///< absent when the search was cancelled
  std::optional<PhaseSeconds> seconds;     ///< a search run in one call (not one scheduled as jobs)
  bool operator==(const SearchResult&) const = default;
};

/// The equilibrium sphere: how far a settled body stays from rest.
struct SphereResult {
  double rms_speed_over_escape = 0;  ///< peak rms speed / escape speed
  double radius_change = 0;          ///< relative change of the rms radius
  double outer_radius_change = 0;    ///< relative change of the outermost radius
  std::int64_t lifted_particles = 0; ///< beyond the initial outer radius + half a spacing
  double escape_speed = 0;           ///< m/s
  double crossing_time = 0;          ///< 2R/c, s
  double settle_crossing_times = 0;  ///< how long the body settled, in crossing times 2R/c (at most 5)
  double settle_rest_speed = 0;      ///< rms speed / escape speed when settling ended (damped)
  // Reported under "metrics":
  double central_pressure_model = 0; ///< hydrostatic model, Pa
  double settle_seconds = 0;         ///< wall time, s
  bool operator==(const SphereResult&) const = default;
};

/// One sample of the Evrard collapse's energies (G = M = R = 1 units).
struct EnergySample {
  double t = 0, kinetic = 0, thermal = 0, potential = 0, total = 0;
  bool operator==(const EnergySample&) const = default;
};

/// Mass-weighted L1 of the Evrard profiles against the 1D reference.
struct EvrardProfiles {
  double time = 0;        ///< "profile_time"
  double l1_log_rho = 0;  ///< "profile_l1_log_rho"
  double l1_v_r = 0;
  double l1_log_u = 0;
  bool operator==(const EvrardProfiles&) const = default;
};

struct EvrardResult {
  std::vector<EnergySample> history;
  double energy_relative_error_max = 0;
  double initial_total_energy = 0;
  std::optional<EvrardProfiles> profiles;  ///< when the run reached the comparison time
  // Reported under "metrics" (energy extremes of the reference and of the run):
  double reference_kinetic_max = 0, reference_thermal_max = 0, reference_potential_min = 0;
  double kinetic_max = 0, thermal_max = 0, potential_min = 0;
  bool operator==(const EvrardResult&) const = default;
};

/// The result of a run: the common core, and what its kind of scene reports.
struct Result {
  bool ok = false;
  std::string error;                 ///< reason when !ok
  std::int64_t steps = 0;
  /// Rate updates of moving particles (hydro runs and a collision's hydro phase): N x steps on one
  /// global step, fewer with individual time steps.
  std::int64_t particle_updates = 0;
  double wall_seconds = 0;           ///< s
  std::int64_t particles = 0;
  double t_end = 0;                  ///< time reached, s
  double energy_relative_error = 0;  ///< |E(t) - E(0)| / |E(0)| (or / E scale)
  std::optional<L1Error> l1;         ///< when compared against an exact solution
  std::vector<std::string> physics;  ///< what the run chose to model, in words
  /// How this run was carried out, apart from what it found: a resumption from a checkpoint, the wall
  /// time per phase. An uninterrupted run and a resumed one differ here (and in their wall times),
  /// never in `physics` or the results. The JSON "provenance" object also holds the hydro's
  /// neighbour-list builds.
  std::vector<std::string> provenance;
  std::variant<std::monostate, HydroResult, CollisionResult, SearchResult, SphereResult, EvrardResult> problem;

  /// The part of kind T, made (empty) if the result holds none yet.
  template <class T>
  T& as() {
    if (!std::holds_alternative<T>(problem)) problem.template emplace<T>();
    return std::get<T>(problem);
  }
  /// The part of kind T, or null.
  template <class T>
  const T* get() const { return std::get_if<T>(&problem); }
};

}  // namespace qdstar::results
