// Tests for engine/analysis/qdstar_search on the recorded searches: the 26 strengthless-basalt
// searches of docs/benchmarks.md ("Q_D* searches", from docs/benchmarks_bodies.json) replayed against
// an oracle made of their own runs. A proposal at an impactor size (multiple of the Q quantum) that ran
// gets that run's M_lr/M_t; any other Q gets the interpolation, linear in ln Q, between the recorded
// runs next to it (beyond them: linear to f = 1 at Q = 0 below, f0 (Q0/Q)^1.5 above). The oracle is
// noise-free between recorded runs, so a replay is a what-if, not a new measurement; the estimate is
// compared with the recorded one within their combined uncertainty.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "analysis/line_fit.hpp"
#include "analysis/qdstar_search.hpp"

namespace qdstar::analysis {
namespace {

struct Recorded {
  double radius_km;
  int particles;
  double speed;          // m/s
  double angle;          // degrees
  double q_guess;        // LS12 c* = 5, J/kg (the first trial)
  double qdstar;         // the recorded estimate, J/kg (0: the search failed)
  double sigma;          // its 1-sigma, J/kg (0: none)
  std::vector<std::pair<double, double>> runs;  // (Q J/kg, M_lr/M_t) of the ok runs, in order
};

// Generated from docs/benchmarks_bodies.json ("qdstar", the runs with ok = 1).
const std::vector<Recorded>& recorded() {
  static const std::vector<Recorded> r = {
    {10, 1000, 3000, 45, 8362.42, 22930.9, 1865, {{9000, 0.84}, {27000, 0.295}, {18000, 0.712}, {31500, 0.318}}},
    {10, 2000, 3000, 45, 8362.42, 16109.8, 592.5, {{9000, 0.8075}, {22500, 0.2845}, {13500, 0.565}, {18000, 0.3985}}},
    {10, 4000, 3000, 45, 8362.42, 9296.68, 400.8, {{7875, 0.594}, {12375, 0.3365}, {4500, 0.85425}, {14625, 0.07575}, {13500, 0.1365}}},
    {10, 20000, 3000, 45, 8362.42, 5979.89, 117, {{8325, 0.19385}, {5175, 0.63165}, {4050, 0.765}, {6750, 0.35695}}},
    {10, 1000, 3000, 0, 8362.42, 7629.27, 2250, {{9000, 0.295}, {4500, 0.968}}},
    {10, 2000, 3000, 0, 8362.42, 5774.1, 0, {{9000, 0.0085}, {2250, 0.9895}, {4500, 0.6645}, {6750, 0.374}}},
    {10, 4000, 3000, 0, 8362.42, 4543.15, 98.73, {{7875, 0.00125}, {1125, 0.996}, {3375, 0.7035}, {5625, 0.04775}, {4500, 0.5}, {2250, 0.865}}},
    {10, 1000, 5000, 45, 13144.8, 25227.3, 1500, {{12500, 0.864}, {50000, 0.022}, {37500, 0.204}, {25000, 0.45}}},
    {10, 2000, 5000, 45, 13144.8, 16831.6, 0, {{12500, 0.6795}, {18750, 0.4205}, {6250, 0.9195}}},
    {10, 4000, 5000, 45, 13144.8, 8733.6, 0, {{12500, 0.0815}, {3125, 0.952}, {6250, 0.712}, {9375, 0.44525}}},
    {10, 1000, 5000, 0, 13144.8, 0, 0, {{12500, 0.154}}},
    {10, 2000, 5000, 0, 13144.8, 6900.81, 3125, {{12500, 0.001}, {6250, 0.558}}},
    {10, 4000, 5000, 0, 13144.8, 4524.9, 1563, {{12500, 0.0005}, {3125, 0.825}, {9375, 0.0005}, {6250, 0.0995}}},
    {100, 1000, 3000, 45, 173850, 523905, 2.06e+04, {{175500, 0.795}, {427500, 0.554}, {643500, 0.382}, {841500, 0.275}}},
    {100, 2000, 3000, 45, 173850, 377849, 3260, {{173250, 0.734}, {326250, 0.565}, {490500, 0.3625}, {632250, 0.211}}},
    {100, 4000, 3000, 45, 173850, 274297, 7597, {{174375, 0.64425}, {262125, 0.51175}, {393750, 0.3475}, {500625, 0.1515}}},
    {100, 8000, 3000, 45, 173850, 218390, 1943, {{173812, 0.5915}, {261000, 0.401375}, {78187.5, 0.804125}, {352125, 0.221}}},
    {100, 1000, 3000, 0, 115338, 66427.3, 1235, {{117000, 0.087}, {40500, 0.755}, {94500, 0.256}, {58500, 0.565}, {76500, 0.384}}},
    {100, 2000, 3000, 0, 115338, 59008.5, 833.8, {{114750, 0.021}, {22500, 0.914}, {45000, 0.6555}, {83250, 0.229}, {31500, 0.8365}, {67500, 0.3825}}},
    {100, 4000, 3000, 0, 115338, 52766.1, 1378, {{115875, 0.0105}, {14625, 0.93775}, {40500, 0.6245}, {79875, 0.05475}, {63000, 0.40825}, {22500, 0.88}, {78750, 0.061}, {70875, 0.2605}}},
    {100, 1000, 5000, 45, 210034, 369174, 1.252e+04, {{212500, 0.747}, {425000, 0.411}, {300000, 0.562}, {550000, 0.265}}},
    {100, 2000, 5000, 45, 210034, 258570, 5935, {{212500, 0.6175}, {318750, 0.3875}, {131250, 0.772}, {412500, 0.1305}}},
    {100, 4000, 5000, 45, 210034, 192228, 3399, {{209375, 0.42025}, {140625, 0.67375}, {106250, 0.7755}, {275000, 0.25025}}},
    {100, 1000, 5000, 0, 175840, 71583.4, 2798, {{175000, 0.002}, {12500, 0.999}, {62500, 0.597}, {112500, 0.116}, {37500, 0.914}, {50000, 0.746}, {87500, 0.271}}},
    {100, 2000, 5000, 0, 175840, 60186.1, 150.5, {{175000, 0.001}, {18750, 0.9695}, {62500, 0.466}, {43750, 0.725}, {50000, 0.646}, {81250, 0.208}}},
    {100, 4000, 5000, 0, 175840, 56545.3, 918.7, {{175000, 0.0015}, {18750, 0.92425}, {56250, 0.52175}, {106250, 0.01325}, {78125, 0.154}, {40625, 0.722}, {62500, 0.431}}},
  };
  return r;
}

std::string name(const Recorded& c) {
  return std::to_string(static_cast<int>(c.radius_km)) + " km, N " + std::to_string(c.particles) + ", " +
         std::to_string(static_cast<int>(c.speed)) + " m/s, " + std::to_string(static_cast<int>(c.angle)) + " deg";
}

double quantum(const Recorded& c) { return c.speed * c.speed / (2.0 * c.particles); }

double oracle(const Recorded& c, double q) {
  const double dq = quantum(c);
  std::vector<std::pair<double, double>> p = c.runs;
  for (const auto& [qr, f] : p)
    if (std::llround(qr / dq) == std::llround(q / dq)) return f;
  std::sort(p.begin(), p.end());
  if (q < p.front().first) return 1.0 - (1.0 - p.front().second) * q / p.front().first;
  if (q > p.back().first) return p.back().second * std::pow(p.back().first / q, 1.5);
  for (std::size_t k = 1; k < p.size(); ++k)
    if (q <= p[k].first) {
      const double t = std::log(q / p[k - 1].first) / std::log(p[k].first / p[k - 1].first);
      return p[k - 1].second + t * (p[k].second - p[k - 1].second);
    }
  return p.back().second;
}

struct Replay {
  std::vector<Trial> runs;
  Decision last;
};

Replay replay(const Recorded& c) {
  SearchSpec s;
  s.target_mass = 1.0;  // not used by the choices
  s.speed = c.speed;
  s.q_guess = c.q_guess;
  s.q_quantum = quantum(c);
  Replay out;
  for (int k = 0; k < 40; ++k) {
    out.last = next_step(s, out.runs);
    if (out.last.kind != Decision::Kind::kRun) break;
    const double f = oracle(c, out.last.next_q);
    out.runs.push_back({out.last.next_q, out.last.next_q, f, f, true});
  }
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

TEST(QdstarRecorded, TheOracleReproducesTheRecordedRuns) {
  for (const Recorded& c : recorded())
    for (const auto& [q, f] : c.runs) EXPECT_EQ(oracle(c, q), f) << name(c);
}

TEST(QdstarRecorded, NoMoreRunsThanRecordedAndFewerOnTheMedian) {
  std::vector<double> before, after;
  for (const Recorded& c : recorded()) {
    const Replay r = replay(c);
    const int n = static_cast<int>(r.runs.size()), n0 = static_cast<int>(c.runs.size());
    EXPECT_LE(n, n0) << name(c) << ": " << r.last.reason;
    // The table of docs/benchmarks.md ("Fewer runs per search").
    std::printf("| %s | %d | %.4g | %d | %.4g +- %.2g | %s |\n", name(c).c_str(), n0, c.qdstar, n, r.last.estimate.qdstar,
                r.last.estimate.qdstar_uncertainty, r.last.kind == Decision::Kind::kDone ? "done" : r.last.reason.substr(0, 18).c_str());
    before.push_back(n0);
    after.push_back(n);
  }
  // Measured: 114 runs in all before, 88 after; the median 4 before, 3 after; the longest 8 before, 6 after.
  double total0 = 0, total = 0;
  for (std::size_t k = 0; k < before.size(); ++k) { total0 += before[k]; total += after[k]; }
  std::printf("runs: %.0f before, %.0f after; median %.1f before, %.1f after\n", total0, total, median(before), median(after));
  EXPECT_LT(total, total0);
  EXPECT_EQ(median(before), 4.0);
  EXPECT_LT(median(after), median(before));
  EXPECT_LE(*std::max_element(after.begin(), after.end()), 6.0);
}

TEST(QdstarRecorded, TheSameQdstarWithinTheUncertainties) {
  // Every search that ended with an estimate ends with one again, within the combined 1-sigma
  // uncertainty x 2 of the recorded one (measured: at most 0.81 combined sigma, 4.4% of Q_D*).
  int compared = 0;
  for (const Recorded& c : recorded()) {
    const Replay r = replay(c);
    const Estimate& e = r.last.estimate;
    if (c.qdstar == 0) {
      EXPECT_NE(r.last.kind, Decision::Kind::kDone) << name(c);
      continue;
    }
    ASSERT_TRUE(std::isfinite(e.qdstar)) << name(c) << ": " << r.last.reason;
    if (c.sigma == 0 || !std::isfinite(e.qdstar_uncertainty)) continue;
    const double combined = std::hypot(c.sigma, e.qdstar_uncertainty);
    EXPECT_LT(std::abs(e.qdstar - c.qdstar), 2.0 * combined) << name(c) << ": " << e.qdstar << " against " << c.qdstar;
    EXPECT_LT(std::abs(e.qdstar / c.qdstar - 1.0), 0.06) << name(c);
    ++compared;
  }
  EXPECT_GE(compared, 18);
}

TEST(QdstarRecorded, AStoredGuessSavesRuns) {
  // The server's first trial (JobManager::stored_guess): the recorded Q_D* of the same target at the
  // nearest other resolution in ln N (the lower on a tie), against LS12 c* = 5, on the searches that
  // have one. The oracle is the same; only the first trial moves.
  int with_ls12 = 0, with_stored = 0, searches = 0;
  for (const Recorded& c : recorded()) {
    const Recorded* best = nullptr;
    for (const Recorded& o : recorded()) {
      if (&o == &c || o.qdstar == 0 || o.radius_km != c.radius_km || o.speed != c.speed || o.angle != c.angle) continue;
      const double d = std::abs(std::log(static_cast<double>(o.particles) / c.particles));
      const double db = best ? std::abs(std::log(static_cast<double>(best->particles) / c.particles)) : 0;
      if (!best || d < db || (d == db && o.particles < best->particles)) best = &o;
    }
    if (!best) continue;
    Recorded g = c;
    g.q_guess = best->qdstar;
    const int n0 = static_cast<int>(replay(c).runs.size()), n1 = static_cast<int>(replay(g).runs.size());
    std::printf("%s: first trial at the Q_D* of N %d: %d runs (LS12 first: %d)\n", name(c).c_str(), best->particles, n1, n0);
    with_ls12 += n0;
    with_stored += n1;
    ++searches;
  }
  std::printf("%d searches: %d runs with LS12 first, %d with the stored Q_D* first\n", searches, with_ls12, with_stored);
  EXPECT_GE(searches, 20);
  EXPECT_LT(with_stored, with_ls12);
}

TEST(QdstarRecorded, WhereTheConstantsComeFrom) {
  // SearchSpec::f_scatter: the residual s of the window line, pooled over the recorded searches with
  // >= 3 window runs (SSR summed over sum of n - 2). kShatteredJump: Q/Q_D* of the runs that left
  // 0 < M_lr/M_t < 0.1 in searches with an estimate.
  const auto pooled = [](int min_particles) {
    double ssr = 0;
    int dof = 0;
    for (const Recorded& c : recorded()) {
      if (c.particles < min_particles) continue;
      std::vector<double> x, y;
      for (const auto& [q, f] : c.runs)
        if (f > kWindowLo && f < kWindowHi) { x.push_back(q); y.push_back(f); }
      if (x.size() < 3) continue;
      ssr += least_squares(x, y).ssr;
      dof += static_cast<int>(x.size()) - 2;
    }
    std::printf("pooled s over N >= %d: %.4f (%d degrees of freedom)\n", min_particles, std::sqrt(ssr / dof), dof);
    return std::sqrt(ssr / dof);
  };
  EXPECT_NEAR(pooled(2000), SearchSpec{}.f_scatter, 0.002);  // evaluated 0.0293
  EXPECT_NEAR(pooled(4000), SearchSpec{}.f_scatter, 0.003);  // evaluated 0.0316
  EXPECT_GT(pooled(1000), SearchSpec{}.f_scatter);           // the 1,000-particle rows scatter more (0.040)
  double lo = 1e300, hi = 0, log_sum = 0;
  int runs = 0, searches = 0;
  for (const Recorded& c : recorded()) {
    if (c.qdstar == 0) continue;
    bool any = false;
    for (const auto& [q, f] : c.runs)
      if (f > 0 && f < kWindowLo) {
        lo = std::min(lo, q / c.qdstar);
        hi = std::max(hi, q / c.qdstar);
        log_sum += std::log(q / c.qdstar);
        ++runs;
        any = true;
      }
    searches += any;
  }
  std::printf("%d runs in %d searches left 0 < M_lr/M_t < 0.1 at Q/Q_D* %.2f-%.2f, geometric mean %.2f\n", runs, searches, lo,
              hi, std::exp(log_sum / runs));
  // Evaluated: 19 runs in 13 searches, 1.24-3.09, geometric mean 1.87.
  EXPECT_GT(kShatteredJump, lo);
  EXPECT_LT(kShatteredJump, hi);
}

}  // namespace
}  // namespace qdstar::analysis
