// Tests for engine/analysis/qdstar_search: next_step() driven by a synthetic oracle (the LS12 universal
// law with its super-catastrophic branch, noise-free and with deterministic noise), the quantum and
// no-repeat rules, failed runs, non-monotonic data, determinism, and fit() against a hand-computed
// least-squares example.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <set>
#include <vector>

#include "analysis/qdstar_search.hpp"
#include "analysis/scaling.hpp"
#include "core/error.hpp"

namespace qdstar::analysis {
namespace {

constexpr double kQs = 1.0e5;       // J/kg: the oracle's Q_D*
constexpr double kQuantum = 137.0;  // J/kg: not a divisor of kQs, so realised Q are off the round numbers

/// f(Q) = 1 - Q/(2 Qs) below 1.8 Qs, 0.1 (Q/(1.8 Qs))^-1.5 above.
double oracle(double q) { return q < 1.8 * kQs ? 1.0 - q / (2.0 * kQs) : 0.1 * std::pow(q / (1.8 * kQs), -1.5); }

SearchSpec spec(double guess) {
  SearchSpec s;
  s.target_mass = 1e18;
  s.speed = 3e3;
  s.q_guess = guess;
  s.q_quantum = kQuantum;
  s.max_runs = 12;
  return s;
}

/// The rule before the scatter prior: uncertainties from the residuals alone, done only with 2 window
/// runs on each side.
SearchSpec residual_only(double guess) {
  SearchSpec s = spec(guess);
  s.f_scatter = 0;
  s.tolerance = 0;
  return s;
}

Trial trial(const SearchSpec& s, double q, double f) {
  Trial t;
  t.q = q;
  const double m_p = 2.0 * q * s.target_mass / (s.speed * s.speed);
  t.q_r = reduced_specific_impact_energy(m_p, s.target_mass, s.speed);
  t.lr_fraction = f;
  t.lr_fraction_total = f * s.target_mass / (s.target_mass + m_p);
  return t;
}

/// Deterministic pseudo-noise, uniform in [-amp, amp], independent between runs (splitmix64 of seed, k).
double noise(int k, double amp, int seed) {
  std::uint64_t x = static_cast<std::uint64_t>(seed) * 1000u + static_cast<std::uint64_t>(k) + 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  x ^= x >> 31;
  const double u = static_cast<double>(x >> 11) * 0x1.0p-53;  // [0, 1)
  return amp * (2.0 * u - 1.0);
}

struct Search {
  std::vector<Trial> runs;
  Decision last;
};

/// Drives next_step until it stops; fail_at: run numbers whose trial fails numerically.
Search drive(const SearchSpec& s, double amp, int seed, const std::set<int>& fail_at = {}) {
  Search out;
  for (int step = 0; step < 100; ++step) {
    out.last = next_step(s, out.runs);
    if (out.last.kind != Decision::Kind::kRun) break;
    const int k = static_cast<int>(out.runs.size());
    Trial t = trial(s, out.last.next_q, oracle(out.last.next_q) + noise(k, amp, seed));
    if (fail_at.count(k)) t.ok = false;
    out.runs.push_back(t);
  }
  return out;
}

/// Coverage of 400 noisy searches (200 noise seeds, both first guesses kQs/30 and 30 kQs) under a rule.
struct Coverage {
  int searches = 0, within1 = 0, within3 = 0, runs = 0, three = 0;
  double mean_error = 0;  ///< mean of (Q_D* - kQs)/kQs
  double c1() const { return static_cast<double>(within1) / searches; }
  double c3() const { return static_cast<double>(within3) / searches; }
};

void expect_quantised_and_distinct(const std::vector<Trial>& runs);

/// Every search must end done, with an uncertainty, within `max_error` x kQs of the truth.
Coverage coverage(SearchSpec (*rule)(double), double amp, double max_error) {
  Coverage c;
  for (int seed = 0; seed < 200; ++seed) {
    for (double guess : {kQs / 30.0, kQs * 30.0}) {
      const Search r = drive(rule(guess), amp, seed);
      EXPECT_EQ(r.last.kind, Decision::Kind::kDone) << "seed " << seed << ": " << r.last.reason;
      const Estimate& e = r.last.estimate;
      EXPECT_GT(e.qdstar_uncertainty, 0.0) << "seed " << seed;
      EXPECT_NEAR(e.qdstar, kQs, max_error * kQs) << "seed " << seed;
      const double z = std::abs(e.qdstar - kQs) / e.qdstar_uncertainty;
      ++c.searches;
      c.within1 += z < 1;
      c.within3 += z < 3;
      c.three += e.points_above + e.points_below == 3;
      c.runs += static_cast<int>(r.runs.size());
      c.mean_error += (e.qdstar - kQs) / kQs / 400.0;
      if (seed < 10) expect_quantised_and_distinct(r.runs);
    }
  }
  return c;
}

void expect_quantised_and_distinct(const std::vector<Trial>& runs) {
  std::set<long long> seen;
  for (const Trial& t : runs) {
    const double n = t.q / kQuantum;
    EXPECT_GE(n, 1.0);
    EXPECT_NEAR(n, std::round(n), 1e-9) << "Q = " << t.q << " is not a multiple of the quantum";
    EXPECT_TRUE(seen.insert(std::llround(n)).second) << "Q = " << t.q << " proposed twice";
  }
}

TEST(QdstarSearch, NoiseFreeFromBothSides) {
  for (double guess : {kQs / 30.0, kQs * 30.0}) {
    // The default rule stops at 3 window runs: the line is exact, and with the scatter prior
    // f_scatter = 0.03 and slope -1/(2 Qs) sigma is at least 0.03 x 2 Qs / sqrt(3) = 3.5% of Qs.
    const SearchSpec d = spec(guess);
    const Search r3 = drive(d, 0.0, 0);
    ASSERT_EQ(r3.last.kind, Decision::Kind::kDone) << r3.last.reason;
    EXPECT_GE(r3.last.estimate.points_below, 1);
    EXPECT_GE(r3.last.estimate.points_above, 1);
    EXPECT_GE(r3.last.estimate.points_below + r3.last.estimate.points_above, 3);
    EXPECT_NEAR(r3.last.estimate.qdstar, kQs, 1e-6 * kQs);
    EXPECT_LE(r3.last.estimate.qdstar_uncertainty, d.tolerance * r3.last.estimate.qdstar);
    EXPECT_GE(r3.last.estimate.qdstar_uncertainty, 0.03 * 2.0 / std::sqrt(3.0) * kQs * (1 - 1e-9));
    EXPECT_NE(r3.last.reason.find("tolerance"), std::string::npos) << r3.last.reason;
    expect_quantised_and_distinct(r3.runs);

    const SearchSpec s = residual_only(guess);
    const Search r = drive(s, 0.0, 0);
    EXPECT_GT(r.runs.size(), r3.runs.size());
    ASSERT_EQ(r.last.kind, Decision::Kind::kDone) << r.last.reason;
    EXPECT_LE(static_cast<int>(r.runs.size()), s.max_runs);
    EXPECT_GE(r.last.estimate.points_below, 2);
    EXPECT_GE(r.last.estimate.points_above, 2);
    // The window lies on the linear branch, so the linear fit is exact up to round-off; 2% is the brief.
    EXPECT_NEAR(r.last.estimate.qdstar, kQs, 0.02 * kQs);
    EXPECT_NEAR(r.last.estimate.qdstar, kQs, 1e-6 * kQs);
    // The log fit is a cross-check of the fit form: f = 1 - Q/(2 Qs) is concave in ln Q, so the line in
    // ln Q through window points spread over 0.3-1.7 Qs crosses 1/2 low (evaluated: 11-12% low).
    EXPECT_LT(r.last.estimate.qdstar_log_fit, r.last.estimate.qdstar);
    EXPECT_GT(r.last.estimate.qdstar_log_fit, 0.85 * kQs);
    expect_quantised_and_distinct(r.runs);
  }
}

TEST(QdstarSearch, QrdStarFromTheTotalMassFraction) {
  // With f_tot = f M_t/M_tot and Q_R = Q M_t/M_tot (to first order in m_p/M_t) the Q*_RD estimate is
  // positive, below Q_D* and within a few percent of the exact crossing of the oracle, found here by
  // bisection on the same (Q_R, f_tot) relation.
  const SearchSpec s = spec(kQs / 30.0);
  const Search r = drive(s, 0.0, 0);
  ASSERT_EQ(r.last.kind, Decision::Kind::kDone);
  double lo = 1.0, hi = 1.8 * kQs;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (trial(s, mid, oracle(mid)).lr_fraction_total > 0.5 ? lo : hi) = mid;
  }
  const double q_r_true = trial(s, lo, oracle(lo)).q_r;
  // The (Q_R, f_tot) relation is slightly curved (m_p/M_t ~ 0.02 here): a 1% tolerance covers the
  // linear fit's curvature error (evaluated: ~0.1%).
  EXPECT_NEAR(r.last.estimate.q_rd_star, q_r_true, 0.01 * q_r_true);
  EXPECT_LT(r.last.estimate.q_rd_star, r.last.estimate.qdstar);
  EXPECT_GT(r.last.estimate.q_rd_star_uncertainty, 0.0);
}

TEST(QdstarSearch, NoisyTruthWithinThreeSigma) {
  // With n window points the error over the delta-method sigma follows Student's t with n - 2 degrees of
  // freedom (residual-based sigma): for the n = 4 the search stops at, 3 sigma covers 90.4% and 1 sigma
  // 57.7% (not 99.7% / 68%). So the test is statistical, over 400 searches (200 noise seeds, both
  // guesses): the binomial spread of a coverage is ~1.5-2.5%, and the bands below are 3 of those
  // around the t prediction (measured: 89.3% and 57.8%). Each search must also finish within max_runs
  // and land within 10% (noise +-0.03 in f moves a 4-point crossing by at most ~8%, measured).
  // The residual-only rule (f_scatter = 0, tolerance = 0).
  const Coverage c = coverage(residual_only, 0.03, 0.1);
  EXPECT_GT(c.c3(), 0.85);
  EXPECT_LT(c.c3(), 0.96);
  EXPECT_GT(c.c1(), 0.50);
  EXPECT_LT(c.c1(), 0.66);
  // Unbiased to well below the noise: measured +0.25%.
  EXPECT_LT(std::abs(c.mean_error), 0.01);
}

TEST(QdstarSearch, NoisyTruthWithTheScatterPrior) {
  // The default rule on noise whose standard deviation is the prior's f_scatter = 0.03 (uniform in
  // +-0.052 = 0.03 sqrt 3): sigma assumes at least the true scatter, so 1 and 3 sigma cover at least
  // the normal 68.3% and 99.7%, less 3 binomial standard deviations of 400 searches (2.3% and 0.3%),
  // whether the search stopped at 3 window runs or at 2 on each side. Each lands within 15% (3 sigma of
  // a 3-run stop at the 5% tolerance). It needs fewer runs than the residual-only rule on the same noise.
  const double amp = 0.03 * std::sqrt(3.0);
  const Coverage c = coverage(spec, amp, 0.15), old = coverage(residual_only, amp, 0.15);
  EXPECT_GT(c.c1(), 0.683 - 0.023) << "1-sigma coverage";
  EXPECT_GT(c.c3(), 0.997 - 0.003) << "3-sigma coverage";
  EXPECT_LT(c.runs, old.runs);
  EXPECT_GT(c.three, 0);
  std::printf("coverage 1 sigma %.3f, 3 sigma %.3f; runs %d (residual-only %d); 3-run stops %d of %d\n", c.c1(), c.c3(),
              c.runs, old.runs, c.three, c.searches);
}

TEST(QdstarSearch, NoisyFixedSeedWithinThreeSigma) {
  // One fixed noise sequence from each side, as a worked case (seed 0).
  for (double guess : {kQs / 30.0, kQs * 30.0}) {
    const Search r = drive(spec(guess), 0.03, 0);
    ASSERT_EQ(r.last.kind, Decision::Kind::kDone) << r.last.reason;
    EXPECT_LT(std::abs(r.last.estimate.qdstar - kQs), 3.0 * r.last.estimate.qdstar_uncertainty)
        << r.last.estimate.qdstar << " +- " << r.last.estimate.qdstar_uncertainty;
  }
}

TEST(QdstarSearch, Deterministic) {
  const Search a = drive(spec(kQs * 30.0), 0.03, 3), b = drive(spec(kQs * 30.0), 0.03, 3);
  ASSERT_EQ(a.runs.size(), b.runs.size());
  for (std::size_t k = 0; k < a.runs.size(); ++k) EXPECT_EQ(a.runs[k].q, b.runs[k].q);
  EXPECT_EQ(a.last.estimate.qdstar, b.last.estimate.qdstar);
}

TEST(QdstarSearch, FailedTrialsAreSkippedButCounted) {
  // The first and the fourth run fail: the search still converges, without reusing their Q.
  const SearchSpec s = spec(kQs / 30.0);
  const Search r = drive(s, 0.0, 0, {0, 3});
  ASSERT_EQ(r.last.kind, Decision::Kind::kDone) << r.last.reason;
  EXPECT_FALSE(r.runs[0].ok);
  EXPECT_FALSE(r.runs[3].ok);
  EXPECT_NEAR(r.last.estimate.qdstar, kQs, 1e-6 * kQs);
  expect_quantised_and_distinct(r.runs);
  // A failed run's (nonsense) fraction does not enter the fit.
  std::vector<Trial> runs = r.runs;
  runs[3].lr_fraction = 0.45;
  EXPECT_EQ(fit(runs).qdstar, r.last.estimate.qdstar);
  // Every run failing: max_runs ends the search.
  SearchSpec few = s;
  few.max_runs = 3;
  const Search all_fail = drive(few, 0.0, 0, {0, 1, 2});
  EXPECT_EQ(all_fail.runs.size(), 3u);
  EXPECT_EQ(all_fail.last.kind, Decision::Kind::kFailed);
  EXPECT_NE(all_fail.last.reason.find("max_runs"), std::string::npos);
}

TEST(QdstarSearch, MaxRunsReached) {
  SearchSpec s = spec(kQs / 30.0);
  s.max_runs = 2;
  const Search r = drive(s, 0.0, 0);
  EXPECT_EQ(r.runs.size(), 2u);
  EXPECT_EQ(r.last.kind, Decision::Kind::kFailed);
}

TEST(QdstarSearch, NonMonotonicDataFail) {
  // f increasing with Q through the window: two runs on each side but a positive slope.
  const SearchSpec s = spec(kQs);
  std::vector<Trial> runs;
  const double q[4] = {1e5, 2e5, 3e5, 4e5}, f[4] = {0.3, 0.4, 0.6, 0.7};
  for (int k = 0; k < 4; ++k) runs.push_back(trial(s, q[k] - std::fmod(q[k], kQuantum), f[k]));
  const Decision d = next_step(s, runs);
  EXPECT_EQ(d.kind, Decision::Kind::kFailed);
  EXPECT_NE(d.reason.find("non-monotonic"), std::string::npos) << d.reason;
}

TEST(QdstarSearch, SingleParticleImpactorAlreadyDisrupts) {
  // Every run below 1/2 and the smallest possible impactor (one quantum) already ran.
  const SearchSpec s = spec(kQuantum);
  const std::vector<Trial> runs{trial(s, kQuantum, 0.2)};
  const Decision d = next_step(s, runs);
  EXPECT_EQ(d.kind, Decision::Kind::kFailed);
  EXPECT_NE(d.reason.find("no unused multiple"), std::string::npos) << d.reason;
}

TEST(QdstarSearch, BadSpecThrows) {
  SearchSpec s = spec(kQs);
  s.q_quantum = 0;
  EXPECT_THROW(next_step(s, {}), InvalidInput);
  s = spec(kQs);
  s.speed = -1;
  EXPECT_THROW(next_step(s, {}), InvalidInput);
}

TEST(QdstarSearch, FirstProposalIsTheRoundedGuess) {
  const Decision d = next_step(spec(1000.0), {});
  ASSERT_EQ(d.kind, Decision::Kind::kRun);
  EXPECT_DOUBLE_EQ(d.next_q, 7 * kQuantum);  // 1000/137 = 7.3
  EXPECT_DOUBLE_EQ(next_step(spec(1.0), {}).next_q, kQuantum);  // at least one particle
}

TEST(QdstarFit, HandComputedFourPoints) {
  // (Q, f) = (1, 0.8), (2, 0.65), (3, 0.35), (4, 0.25) x 1e4 J/kg. By hand, with x = Q/1e4:
  // xbar = 2.5, Sxx = 5, Sxy = -0.975 -> b = -0.195, a = 1.0; x* = (0.5 - a)/b = 2.564102564...;
  // residuals -0.005, 0.04, -0.065, 0.03 -> SSR = 0.00675, s^2 = SSR/2 = 0.003375;
  // sigma = s/|b| sqrt(1/4 + (x* - 2.5)^2/5) = 0.1492055...
  std::vector<Trial> runs;
  const double q[4] = {1e4, 2e4, 3e4, 4e4}, f[4] = {0.8, 0.65, 0.35, 0.25};
  for (int k = 0; k < 4; ++k) {
    Trial t;
    t.q = q[k];
    t.lr_fraction = f[k];
    t.q_r = 0.5 * q[k];  // an exact relation: Q*_RD = Q_D*/2 with the same relative uncertainty
    t.lr_fraction_total = f[k];
    runs.push_back(t);
  }
  const double x_star = 0.5 / 0.195;
  const double sigma = std::sqrt(0.003375) / 0.195 * std::sqrt(0.25 + (x_star - 2.5) * (x_star - 2.5) / 5.0);
  const Estimate e = fit(runs);
  EXPECT_EQ(e.points_above, 2);
  EXPECT_EQ(e.points_below, 2);
  // Round-off of a 4-point sum: 1e-12 relative.
  EXPECT_NEAR(e.qdstar, 1e4 * x_star, 1e-12 * 1e4 * x_star);
  EXPECT_NEAR(e.qdstar_uncertainty, 1e4 * sigma, 1e-10 * 1e4 * sigma);
  EXPECT_NEAR(1e4 * sigma, 1492.055, 0.001);  // the hand value above
  EXPECT_NEAR(e.q_rd_star, 0.5e4 * x_star, 1e-12 * 1e4 * x_star);
  EXPECT_NEAR(e.q_rd_star_uncertainty, 0.5e4 * sigma, 1e-10 * 1e4 * sigma);
  // Log fit by hand: ln Q = ln 1e4 + (0, ln 2, ln 3, ln 4); slope and crossing from the same formulas.
  std::vector<double> lx{0, std::log(2.0), std::log(3.0), std::log(4.0)};
  double lbar = 0, fbar = 0;
  for (int k = 0; k < 4; ++k) { lbar += lx[k] / 4; fbar += f[k] / 4; }
  double sxx = 0, sxy = 0;
  for (int k = 0; k < 4; ++k) { sxx += (lx[k] - lbar) * (lx[k] - lbar); sxy += (lx[k] - lbar) * (f[k] - fbar); }
  const double slope = sxy / sxx;
  EXPECT_NEAR(e.qdstar_log_fit, 1e4 * std::exp(lbar + (0.5 - fbar) / slope), 1e-9 * 1e4);
  // Runs outside the window or not ok do not count.
  Trial out = runs[0];
  out.lr_fraction = 0.95;
  Trial bad = runs[1];
  bad.ok = false;
  runs.push_back(out);
  runs.push_back(bad);
  EXPECT_EQ(fit(runs).qdstar, e.qdstar);
}

TEST(QdstarFit, TooFewPoints) {
  Trial t;
  t.q = 1e4;
  t.lr_fraction = 0.5;
  const Estimate e = fit({t});
  EXPECT_TRUE(std::isnan(e.qdstar));
  EXPECT_EQ(e.points_above, 1);
}

}  // namespace
}  // namespace qdstar::analysis

// The case met in the benchmark (4,000 target particles, 3 km/s, 45 degrees): runs at 1, 2, 3, 7 and 11
// quanta; the line through the two window runs aims below the run at 3 quanta that left 0.907. The next
// trial must fall between 3 and 7 quanta, not fail.
TEST(QdstarSearch, StaysInsideTheWindowWhenTheLineAimsPastAnIntactRun) {
  using namespace qdstar::analysis;
  SearchSpec spec;
  spec.target_mass = 1.13e16;
  spec.speed = 3000;
  spec.q_guess = 7875;
  spec.q_quantum = 1125;
  const std::vector<Trial> runs = {{7875, 7800, 0.587, 0.58, true}, {12375, 12200, 0.362, 0.36, true},
                                   {3375, 3370, 0.907, 0.906, true}, {2250, 2248, 0.949, 0.949, true},
                                   {1125, 1124, 0.984, 0.984, true}};
  const Decision d = next_step(spec, runs);
  ASSERT_EQ(d.kind, Decision::Kind::kRun) << d.reason;
  EXPECT_GT(d.next_q, 3375);
  EXPECT_LT(d.next_q, 7875);
  EXPECT_DOUBLE_EQ(std::fmod(d.next_q, 1125.0), 0.0);
}

// 2,000 target particles head-on at 3 km/s (quantum 2,250 J/kg): a second point above 1/2 would need an
// impactor between 1 and 3 particles, and both 1 and 2 ran. The search stops and says why, keeping the
// estimate, instead of walking to ever larger impactors.
TEST(QdstarSearch, ResolutionLimitedStopsWithTheReason) {
  using namespace qdstar::analysis;
  SearchSpec spec;
  spec.target_mass = 1.13e16;
  spec.speed = 3000;
  spec.q_guess = 9000;
  spec.q_quantum = 2250;
  const std::vector<Trial> runs = {{9000, 8990, 0.0495, 0.049, true}, {2250, 2249, 0.99, 0.99, true},
                                   {4500, 4498, 0.657, 0.657, true}, {6750, 6745, 0.368, 0.368, true}};
  const Decision d = next_step(spec, runs);
  EXPECT_EQ(d.kind, Decision::Kind::kFailed);
  EXPECT_NE(d.reason.find("resolution-limited"), std::string::npos) << d.reason;
  EXPECT_NEAR(d.estimate.qdstar, 5722, 5);  // the line through 4500 and 6750
}

// The benchmark's 10 km head-on search at 5 km/s with 4,000 particles (quantum 3,125 J/kg): 1 particle
// left 0.825, 2 left 0.0995 (just outside the window), 3 and 4 left 0.0005. One window run: no line, so
// the resolution-limited stop reports the interpolation between the bracketing runs 1 and 2.
TEST(QdstarFit, BracketEstimateBetweenTheInnermostRuns) {
  using namespace qdstar::analysis;
  const std::vector<Trial> runs = {{12500, 12480, 0.0005, 0.0005, true}, {3125, 3124, 0.825, 0.8248, true},
                                   {9375, 9370, 0.0005, 0.0005, true}, {6250, 6245, 0.0995, 0.0994, true},
                                   {4700, 4690, 0.2, 0.2, false}};  // a failed run is not used
  EXPECT_TRUE(std::isnan(fit(runs).qdstar));
  const Estimate e = bracket_estimate(runs);
  EXPECT_NEAR(e.qdstar, 3125 + (0.825 - 0.5) / (0.825 - 0.0995) * 3125, 1e-9);  // 4525.0
  EXPECT_DOUBLE_EQ(e.qdstar_uncertainty, 0.5 * (6250 - 3125));
  EXPECT_NEAR(e.q_rd_star, 3124 + (0.8248 - 0.5) / (0.8248 - 0.0994) * (6245 - 3124), 1e-9);
  EXPECT_EQ(e.points_above, 1);
  EXPECT_EQ(e.points_below, 0);
  // The search's stop reports it: no whole-particle impactor between 1 and 2 quanta is left.
  SearchSpec spec;
  spec.target_mass = 1.13e16;
  spec.speed = 5000;
  spec.q_guess = 12500;
  spec.q_quantum = 3125;
  const Decision d = next_step(spec, runs);
  ASSERT_EQ(d.kind, Decision::Kind::kFailed);
  EXPECT_NE(d.reason.find("resolution-limited"), std::string::npos) << d.reason;
  EXPECT_NE(d.reason.find("bracket"), std::string::npos) << d.reason;
  EXPECT_DOUBLE_EQ(d.estimate.qdstar, e.qdstar);
  // Runs on one side only: no bracket, NaN (the search then fails, as before).
  EXPECT_TRUE(std::isnan(bracket_estimate({{12500, 12480, 0.154, 0.154, true}}).qdstar));
  EXPECT_TRUE(std::isnan(bracket_estimate({{3125, 3124, 0.8, 0.8, true}, {6250, 6245, 0.6, 0.6, true}}).qdstar));
}
