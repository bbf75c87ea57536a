// qdstar engine: the Q_D* search as a pure function of the runs so far (docs/physics.md section 10b,
// "Q_D* search"), so that a scheduler (the server) can run the same search as jobs: next_step() says
// which Q to run next, or that the search is done (with the estimate) or has failed.
//  - Q = m_p v^2/(2 M_t) (Benz & Asphaug 1999); Q_D* is the Q with M_lr/M_t = 1/2.
//  - Q_R = mu v^2/(2 M_tot) (Leinhardt & Stewart 2012); Q*_RD is the Q_R with M_lr/M_tot = 1/2.
//  - Bracketing uses the LS12 universal law f = 1 - Q/(2 Q*) to estimate Q* from the run nearest to the
//    bracket; below f = 0.1, where the recorded runs fall off faster than LS12's super-catastrophic
//    branch, a fixed step down (kShatteredJump).
//  - The estimate: ordinary least squares of f against Q over the window runs (0.1 < f < 0.9, ok runs),
//    solved for f = 1/2, with the delta-method 1-sigma uncertainty from the fit covariance:
//    sigma(Q_D*) = (s/|b|) sqrt(1/n + (Q_D* - Qbar)^2/Sxx) (b the slope, Qbar the mean Q,
//    Sxx = sum (Q - Qbar)^2), with s^2 = max(SSR/(n-2), f_scatter^2): the residual variance, floored by
//    the scatter of M_lr/M_t about the line measured over the recorded searches (f_scatter; 0 = the
//    residuals alone, whose s from n - 2 = 1 or 2 degrees of freedom is unreliable: with residuals
//    alone (Q_D* - truth)/sigma follows Student's t with n - 2 degrees of freedom, and at n = 4 1 sigma
//    covers ~58%, 3 sigma ~90%).
//  - Stopping (docs/physics.md section 10b): >= 2 window runs on each side of 1/2; or, with fewer, >= 3
//    window runs with >= 1 on each side whose line crosses 1/2 inside their Q range with a 1-sigma
//    uncertainty <= tolerance x Q_D* (the floored s, so never from the residuals of 3 points alone).
// Units: Q in J/kg, masses in kg, speeds in m/s; fractions dimensionless.
#pragma once
#include <string>
#include <vector>

namespace qdstar::analysis {

struct SearchSpec {
  double target_mass = 0;  ///< M_t, kg
  double speed = 0;        ///< impact speed, m/s
  double q_guess = 0;      ///< first trial Q, J/kg
  double q_quantum = 0;    ///< Q of one impactor particle (equal-mass particles), J/kg: proposals are n q_quantum, n >= 1
  int max_runs = 12;       ///< runs (ok or failed) before the search gives up
  /// Scatter of M_lr/M_t about the fitted line (dimensionless), the floor of the fit's residual s:
  /// 0.029 pooled over the 21 recorded searches with >= 2,000 target particles (25 degrees of freedom;
  /// 0.032 over those with >= 4,000). 0: the residuals alone.
  double f_scatter = 0.03;
  /// Relative 1-sigma uncertainty of Q_D* at which 3 window runs (>= 1 on each side) end the search,
  /// dimensionless; 0: only 2 window runs on each side do.
  double tolerance = 0.05;
};

/// One finished run.
struct Trial {
  double q = 0;                  ///< realised Q, J/kg
  double q_r = 0;                ///< realised Q_R, J/kg
  double lr_fraction = 0;        ///< M_lr / M_t
  double lr_fraction_total = 0;  ///< M_lr / M_tot
  bool ok = true;                ///< false: the run failed numerically (not fitted; counts toward max_runs)
};

struct Estimate {
  double qdstar = 0;                ///< Q_D*, J/kg (NaN if fewer than 2 distinct Q in the window)
  double qdstar_uncertainty = 0;    ///< 1 sigma, J/kg (NaN if fewer than 3 window points)
  double q_rd_star = 0;             ///< Q*_RD from lr_fraction_total against q_r, J/kg
  double q_rd_star_uncertainty = 0; ///< 1 sigma, J/kg
  int points_below = 0;             ///< window runs with f < 1/2 (Q above Q_D*)
  int points_above = 0;             ///< window runs with f >= 1/2 (Q below Q_D*)
  double qdstar_log_fit = 0;        ///< Q_D* from f linear in ln Q over the same runs, J/kg (cross-check)
};

struct Decision {
  enum class Kind { kRun, kDone, kFailed };
  Kind kind = Kind::kFailed;
  double next_q = 0;   ///< for kRun: the next Q to run, a whole multiple of q_quantum, J/kg
  Estimate estimate;   ///< the fit of the runs so far (complete for kDone)
  std::string reason;  ///< why this decision (for logs and the user)
};

/// Window bounds of the fit: runs with kWindowLo < f < kWindowHi are fitted.
inline constexpr double kWindowLo = 0.1;
inline constexpr double kWindowHi = 0.9;
/// Q of a run that left 0 < M_lr/M_t < 0.1 over Q_D*: 1.24-3.09 for the 19 such runs of 13 recorded
/// searches (geometric mean 1.87; QdstarRecorded.WhereTheConstantsComeFrom), where LS12's
/// super-catastrophic branch predicts 3-10. The next Q is Q/2.5.
inline constexpr double kShatteredJump = 2.5;

/// The fit of the window runs (ok, finite, 0.1 < lr_fraction < 0.9); the Q*_RD fit uses the same runs.
/// f_scatter: the floor of the residual s in the uncertainties (SearchSpec::f_scatter); with 0, two
/// window runs give no uncertainty (NaN).
Estimate fit(const std::vector<Trial>& runs, double f_scatter = 0);
/// For a resolution-limited stop whose window holds too few runs for a line (next_step then returns it): Q_D* where f = 1/2 on
/// the straight line through the innermost bracketing ok runs (the largest Q with f >= 1/2 and the
/// smallest larger Q with f < 1/2), whatever their f; the uncertainty is half the bracket (Q_D* lies
/// inside it where f falls with Q). Q*_RD likewise from lr_fraction_total against q_r of the same two
/// runs. NaN where the runs do not bracket 1/2. Window counts as fit().
Estimate bracket_estimate(const std::vector<Trial>& runs);

/// The next step of the search. Done once the window holds >= 2 runs on each side of f = 1/2 and the
/// fitted slope is negative, or >= 3 runs, >= 1 on each side, within the tolerance (see the top).
/// Otherwise: no ok run yet -> q_guess (then q_guess 1.25^k after k failures);
/// all ok runs on one side -> jump from the run nearest the bracket by the LS12 estimate Q*/Q clamped to
/// [1.5, 10] ([3, 10] when that run has f > 0.9; 10 when f >= 1 or f <= 0), or down by
/// kShatteredJump when it has 0 < f < 0.1; bracketed ->
/// the Q where the line through the window runs and the two innermost bracketing runs predicts
/// f = 0.7 (f = 0.3) for a missing point above (below) 1/2 (0.8 / 0.2 or 0.6 / 0.4 for a second
/// point), clamped to [Q*/4, 4 Q*]. A proposal is rounded to a whole multiple n >= 1 of q_quantum;
/// one that already ran moves to the neighbouring multiple in the needed direction. kFailed when
/// max_runs runs exist without an estimate, when the data are non-monotonic (the fitted slope is not
/// negative), or when no new multiple is left in the needed direction. Throws InvalidInput for a bad spec.
Decision next_step(const SearchSpec& spec, const std::vector<Trial>& runs);

}  // namespace qdstar::analysis
