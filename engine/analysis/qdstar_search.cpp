// qdstar engine: the Q_D* search (see qdstar_search.hpp for the strategy and the fit).
#include "analysis/qdstar_search.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "analysis/line_fit.hpp"
#include "core/error.hpp"

namespace qdstar::analysis {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// x where the line reaches 1/2, and its delta-method 1-sigma uncertainty.
struct Crossing {
  double x = kNaN, sigma = kNaN;
};

/// s2_floor: the least residual variance the uncertainty assumes (f_scatter^2).
Crossing solve_half(const Line& L, double s2_floor = 0) {
  Crossing c;
  if (!L.valid || L.b == 0) return c;
  c.x = (0.5 - L.a) / L.b;
  const double d = c.x - L.xbar;
  const double s2 = s2_floor > 0 ? (std::isnan(L.s2) ? s2_floor : std::max(L.s2, s2_floor)) : L.s2;
  c.sigma = std::sqrt(s2) / std::abs(L.b) * std::sqrt(1.0 / static_cast<double>(L.n) + d * d / L.sxx);
  return c;
}

bool usable(const Trial& t) { return t.ok && std::isfinite(t.q) && t.q > 0 && std::isfinite(t.lr_fraction); }
bool in_window(const Trial& t) { return usable(t) && t.lr_fraction > kWindowLo && t.lr_fraction < kWindowHi; }

std::vector<Trial> window_runs(const std::vector<Trial>& runs) {
  std::vector<Trial> w;
  for (const Trial& t : runs)
    if (in_window(t)) w.push_back(t);
  return w;
}

Line window_line(const std::vector<Trial>& w) {
  std::vector<double> x, y;
  for (const Trial& t : w) { x.push_back(t.q); y.push_back(t.lr_fraction); }
  return least_squares(x, y);
}

void validate(const SearchSpec& s) {
  const auto positive = [](const char* field, double v) {
    if (!(v > 0) || !std::isfinite(v)) throw InvalidInput(field, "must be a finite number > 0, got " + std::to_string(v));
  };
  positive("search.target_mass", s.target_mass);
  positive("search.speed", s.speed);
  positive("search.q_guess", s.q_guess);
  positive("search.q_quantum", s.q_quantum);
  if (s.max_runs < 1) throw InvalidInput("search.max_runs", "must be >= 1, got " + std::to_string(s.max_runs));
  if (!(s.f_scatter >= 0 && s.f_scatter < 0.5))
    throw InvalidInput("search.f_scatter", "must be in [0, 0.5), got " + std::to_string(s.f_scatter));
  if (!(s.tolerance >= 0 && s.tolerance < 1))
    throw InvalidInput("search.tolerance", "must be in [0, 1), got " + std::to_string(s.tolerance));
}

Decision failed(Decision d, std::string reason) {
  d.kind = Decision::Kind::kFailed;
  d.reason = std::move(reason);
  return d;
}

/// Round q to a whole multiple n >= 1 of the quantum not yet run, moving by dir (+1 or -1) past the used
/// ones. Returns 0 if none is left in that direction.
long long unused_multiple(double q, double quantum, int dir, const std::set<long long>& used) {
  const double x = q / quantum;
  if (!std::isfinite(x) || x > 1e15) return 0;
  long long n = std::max(1LL, std::llround(x));
  while (used.count(n)) {
    n += dir;
    if (n < 1) return 0;
  }
  return n;
}

}  // namespace

Estimate fit(const std::vector<Trial>& runs, double f_scatter) {
  Estimate e;
  const double s2_floor = f_scatter * f_scatter;
  const std::vector<Trial> w = window_runs(runs);
  for (const Trial& t : w) (t.lr_fraction < 0.5 ? e.points_below : e.points_above) += 1;
  const Crossing q = solve_half(window_line(w), s2_floor);
  e.qdstar = q.x;
  e.qdstar_uncertainty = q.sigma;
  std::vector<double> x, y, lx, ly;
  for (const Trial& t : w) {
    lx.push_back(std::log(t.q));
    ly.push_back(t.lr_fraction);
    if (std::isfinite(t.q_r) && t.q_r > 0 && std::isfinite(t.lr_fraction_total)) {
      x.push_back(t.q_r);
      y.push_back(t.lr_fraction_total);
    }
  }
  const Crossing qr = solve_half(least_squares(x, y), s2_floor);
  e.q_rd_star = qr.x;
  e.q_rd_star_uncertainty = qr.sigma;
  e.qdstar_log_fit = std::exp(solve_half(least_squares(lx, ly)).x);
  return e;
}

Estimate bracket_estimate(const std::vector<Trial>& runs) {
  Estimate e = fit(runs);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  e.qdstar = e.qdstar_uncertainty = e.q_rd_star = e.q_rd_star_uncertainty = e.qdstar_log_fit = nan;
  const Trial* lo = nullptr;  // f >= 1/2, largest Q
  for (const Trial& t : runs)
    if (usable(t) && t.lr_fraction >= 0.5 && (!lo || t.q > lo->q)) lo = &t;
  const Trial* hi = nullptr;  // f < 1/2, smallest Q above lo
  for (const Trial& t : runs)
    if (usable(t) && t.lr_fraction < 0.5 && lo && t.q > lo->q && (!hi || t.q < hi->q)) hi = &t;
  if (!lo || !hi) return e;
  const auto cross = [](double x0, double f0, double x1, double f1) {  // f = 1/2 on the line, inside [x0, x1]
    return f0 >= 0.5 && f1 < 0.5 && x1 > x0 ? x0 + (f0 - 0.5) / (f0 - f1) * (x1 - x0)
                                            : std::numeric_limits<double>::quiet_NaN();
  };
  e.qdstar = cross(lo->q, lo->lr_fraction, hi->q, hi->lr_fraction);
  e.qdstar_uncertainty = 0.5 * (hi->q - lo->q);
  e.qdstar_log_fit = std::exp(cross(std::log(lo->q), lo->lr_fraction, std::log(hi->q), hi->lr_fraction));
  e.q_rd_star = cross(lo->q_r, lo->lr_fraction_total, hi->q_r, hi->lr_fraction_total);
  if (std::isfinite(e.q_rd_star)) e.q_rd_star_uncertainty = 0.5 * (hi->q_r - lo->q_r);
  return e;
}

Decision next_step(const SearchSpec& spec, const std::vector<Trial>& runs) {
  validate(spec);
  Decision d;
  d.estimate = fit(runs, spec.f_scatter);
  const Estimate& e = d.estimate;
  const std::vector<Trial> w = window_runs(runs);
  const auto done = [&](std::string why) {
    d.kind = Decision::Kind::kDone;
    d.reason = "done: " + std::to_string(e.points_above) + " window runs with M_lr/M_t >= 1/2 and " +
               std::to_string(e.points_below) + " below" + why;
    return d;
  };

  if (e.points_below >= 2 && e.points_above >= 2) {
    const Line L = window_line(w);
    if (!L.valid || !(L.b < 0) || !std::isfinite(e.qdstar) || !(e.qdstar > 0))
      return failed(d, "non-monotonic: M_lr/M_t does not decrease with Q over the window runs");
    return done("");
  }
  // Three window runs suffice where they bracket 1/2 and pin Q_D* to the tolerance (the crossing lies
  // between them, the uncertainty assumes at least the measured scatter f_scatter).
  if (spec.tolerance > 0 && spec.f_scatter > 0 && w.size() >= 3 && e.points_below >= 1 && e.points_above >= 1) {
    const Line L = window_line(w);
    const auto [q_min, q_max] = std::minmax_element(w.begin(), w.end(), [](const Trial& a, const Trial& b) { return a.q < b.q; });
    if (L.valid && L.b < 0 && e.qdstar > q_min->q && e.qdstar < q_max->q &&
        e.qdstar_uncertainty <= spec.tolerance * e.qdstar)
      return done(": 1-sigma " + std::to_string(100 * e.qdstar_uncertainty / e.qdstar) + "% <= tolerance " +
                  std::to_string(100 * spec.tolerance) + "%");
  }
  if (static_cast<int>(runs.size()) >= spec.max_runs)
    return failed(d, "max_runs (" + std::to_string(spec.max_runs) + ") reached with " +
                         std::to_string(e.points_above) + " window runs above M_lr/M_t = 1/2 and " +
                         std::to_string(e.points_below) + " below (2 each needed)");

  std::set<long long> used;
  for (const Trial& t : runs)
    if (std::isfinite(t.q) && std::abs(t.q / spec.q_quantum) < 1e15) used.insert(std::llround(t.q / spec.q_quantum));
  std::vector<Trial> ok;
  for (const Trial& t : runs)
    if (usable(t)) ok.push_back(t);

  // Refining (inside): the proposal must stay strictly between the bounds (lo_q, hi_q) of its side; a
  // multiple that ran already moves to the nearest unused one inside them, else the search stops:
  // whole-particle impactors cannot resolve that part of the curve.
  const auto propose = [&](double q, int dir, std::string why, double lo_q = 0,
                           double hi_q = std::numeric_limits<double>::infinity()) {
    long long n = unused_multiple(q, spec.q_quantum, dir, used);
    const bool inside = std::isfinite(hi_q) || lo_q > 0;
    auto ok_n = [&](long long k) {
      const double x = static_cast<double>(k) * spec.q_quantum;
      return k > 0 && (!inside || (x > lo_q && x < hi_q));
    };
    if (inside && !ok_n(n)) n = unused_multiple(q, spec.q_quantum, -dir, used);
    if (inside && !ok_n(n)) {
      std::string note = "the estimate uses the runs so far";
      if (!(std::isfinite(d.estimate.qdstar) && d.estimate.qdstar > 0)) {
        d.estimate = bracket_estimate(runs);
        if (std::isfinite(d.estimate.qdstar))
          note += ": too few window runs for a line, Q_D* interpolated between the two runs that bracket "
                  "M_lr/M_t = 1/2, uncertainty half the bracket";
      }
      return failed(d, "resolution-limited: no unused whole-particle impactor with " + std::to_string(lo_q) +
                           " < Q < " + std::to_string(hi_q) + " J/kg (" + why + "); " + note);
    }
    if (n == 0)
      return failed(d, "no unused multiple of q_quantum left " + std::string(dir < 0 ? "below" : "above") +
                           " Q = " + std::to_string(q) + " J/kg (" + why + ")");
    d.kind = Decision::Kind::kRun;
    d.next_q = static_cast<double>(n) * spec.q_quantum;
    d.reason = std::move(why);
    return d;
  };


  if (ok.empty()) {
    const double k = static_cast<double>(runs.size());  // all failed so far
    return propose(spec.q_guess * std::pow(1.25, k), +1, runs.empty() ? "first trial at q_guess"
                                                                      : "no successful run yet: retry near q_guess");
  }

  const Trial* lo = nullptr;  // f >= 1/2 with the largest Q
  const Trial* hi = nullptr;  // f < 1/2 with the smallest Q
  for (const Trial& t : ok) {
    if (t.lr_fraction >= 0.5) {
      if (!lo || t.q > lo->q) lo = &t;
    } else if (!hi || t.q < hi->q) {
      hi = &t;
    }
  }

  // Bracketing: every run on one side; jump by the LS12 estimate Q*/Q from the innermost run.
  if (!hi) {
    const double f = lo->lr_fraction;
    double factor = 10.0;
    if (f < 1.0) factor = std::clamp(0.5 / (1.0 - f), f > kWindowHi ? 3.0 : 1.5, 10.0);
    return propose(lo->q * factor, +1, "bracketing: every run has M_lr/M_t >= 1/2, raise Q");
  }
  if (!lo) {
    const double f = hi->lr_fraction;
    double factor = 10.0;  // Q / Q*
    if (f >= kWindowLo) factor = std::clamp(2.0 * (1.0 - f), 1.5, 10.0);
    else if (f > 0) factor = kShatteredJump;
    return propose(hi->q / factor, -1, "bracketing: every run has M_lr/M_t < 1/2, lower Q");
  }

  // Refining: a line through the window runs and the innermost bracketing pair.
  std::vector<Trial> model = w;
  for (const Trial* t : {lo, hi})
    if (!in_window(*t)) model.push_back(*t);
  Line L = window_line(model);
  if (!L.valid || !(L.b < 0)) {
    if (!(lo->q < hi->q)) return failed(d, "non-monotonic: a run with M_lr/M_t < 1/2 has a lower Q than one above");
    L = window_line({*lo, *hi});
  }
  const double q_star = (0.5 - L.a) / L.b;
  if (!(q_star > 0)) return failed(d, "non-monotonic: the fitted line does not cross M_lr/M_t = 1/2 at Q > 0");

  const bool need_above = e.points_above < 2, need_below = e.points_below < 2;
  const bool above = need_above && (!need_below || e.points_above <= e.points_below);
  const auto existing = [&](bool side_above) {
    for (const Trial& t : w)
      if ((t.lr_fraction >= 0.5) == side_above) return t.lr_fraction;
    return kNaN;
  };
  double f_target;
  if (above) {
    const double f1 = existing(true);
    f_target = std::isnan(f1) ? 0.7 : (f1 <= 0.7 ? 0.8 : 0.6);
  } else {
    const double f1 = existing(false);
    f_target = std::isnan(f1) ? 0.3 : (f1 >= 0.3 ? 0.2 : 0.4);
  }
  double q = std::clamp((f_target - L.a) / L.b, 0.25 * q_star, 4.0 * q_star);
  // Stay inside the window: not below a run that left M_lr/M_t >= 0.9, nor above one with <= 0.1
  // (a straight line through runs near 1/2 can aim past them); halve the gap to the innermost run.
  double q_intact = 0, q_shattered = std::numeric_limits<double>::infinity();
  for (const Trial& t : ok) {
    if (t.lr_fraction >= kWindowHi) q_intact = std::max(q_intact, t.q);
    if (t.lr_fraction <= kWindowLo) q_shattered = std::min(q_shattered, t.q);
  }
  if (q <= q_intact) q = 0.5 * (q_intact + lo->q);
  if (q >= q_shattered) q = 0.5 * (hi->q + q_shattered);
  return propose(q, above ? -1 : +1,
                 "refining: aim at M_lr/M_t = " + std::to_string(f_target) + " (fit Q_D* ~ " +
                     std::to_string(q_star) + " J/kg)", above ? q_intact : lo->q, above ? hi->q : q_shattered);
}

}  // namespace qdstar::analysis
