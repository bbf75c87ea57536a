// The settling schedule (sim::settle_schedule): five crossing times at most, the last 2.5 under the true
// gravity (ending early at rest), and a gravity boost that keeps the boosted central compression P_c k / A below 1%.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "scene/bodies.hpp"
#include "sim/bodies.hpp"
#include "sim/simulation.hpp"

namespace sm = qdstar::sim;

namespace {
double total_time(const std::vector<sm::SettleStage>& s) {
  double t = 0;
  for (const auto& st : s) t += st.crossing_times;
  return t;
}
}  // namespace

TEST(Settle, ScheduleBoostsGravityWhereTheBodyIsStiff) {
  const double A = 2.67e10;  // basalt, Pa
  // R = 100 km: P_c = 1.02e7 Pa, 0.01 A / P_c = 26 -> the cap 20, stepped down 20, 5, 2, then 1.
  const auto s = sm::settle_schedule(1.02e7, A);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_DOUBLE_EQ(s[0].gravity_factor, 20);
  EXPECT_DOUBLE_EQ(s[1].gravity_factor, 5);
  EXPECT_DOUBLE_EQ(s[2].gravity_factor, 2);
  EXPECT_DOUBLE_EQ(s.back().gravity_factor, 1);
  EXPECT_DOUBLE_EQ(s.back().crossing_times, 2.5);
  EXPECT_DOUBLE_EQ(total_time(s), 5);
  for (std::size_t i = 1; i < s.size(); ++i) EXPECT_LE(s[i].gravity_factor, s[i - 1].gravity_factor);
  // Only the last stage, under the true gravity, may end early at rest, after half a crossing time.
  for (std::size_t i = 0; i + 1 < s.size(); ++i) EXPECT_EQ(s[i].rest_speed, 0);
  EXPECT_DOUBLE_EQ(s.back().rest_speed, sm::kSettleRestSpeed);
  EXPECT_DOUBLE_EQ(s.back().min_crossing_times, 0.5);
}

TEST(Settle, ScheduleKeepsTheBoostedCompressionBelowOnePercent) {
  const double A = 2.67e10;
  // R = 300 km: P_c about 9.2e7 Pa -> k = 2.9, central compression k P_c / A = 1%.
  const auto s = sm::settle_schedule(9.2e7, A);
  EXPECT_NEAR(s[0].gravity_factor, 0.01 * A / 9.2e7, 1e-12);
  EXPECT_LE(s[0].gravity_factor * 9.2e7 / A, 0.01 + 1e-15);
  EXPECT_DOUBLE_EQ(s[1].gravity_factor, 1);  // k / 4 < 1
  // R = 1000 km: P_c = 1.07e9 Pa, already 4% compressed: no boost at all.
  for (const auto& st : sm::settle_schedule(1.07e9, A)) EXPECT_DOUBLE_EQ(st.gravity_factor, 1);
  EXPECT_DOUBLE_EQ(total_time(sm::settle_schedule(1.07e9, A)), 5);
}

TEST(Settle, BodyKeyNamesTheSchemeAndInterpolation) {
  qdstar::scene::Solver s;
  const auto key = sm::body_key(s, 1.0, 6.674e-11, true, "basalt", 1e4, 2000, 1e13);
  EXPECT_NE(key.find("|scheme=gsph|"), std::string::npos) << key;
  EXPECT_NE(key.find("|interp=linear|"), std::string::npos) << key;
  EXPECT_NE(key.find("|settle=4"), std::string::npos) << key;
  s.scheme = qdstar::scene::Scheme::kSPH;
  s.interpolation = qdstar::scene::Interpolation::kCubic;
  const auto sph = sm::body_key(s, 1.0, 6.674e-11, true, "basalt", 1e4, 2000, 1e13);
  EXPECT_NE(sph.find("|scheme=sph|"), std::string::npos) << sph;
  EXPECT_NE(sph.find("|interp=cubic|"), std::string::npos) << sph;
  EXPECT_NE(sph, key);
}

// Extras::gravity_reuse_drift, the settling's reuse of the tree field: a uniform gas ball of 1,000
// particles (G = 1, R = 1), expanding homologously at v = 0.1 r.
namespace {
struct Ball {
  qdstar::Particles<3> p;
  qdstar::eos::MaterialTable mats;
};
Ball expanding_ball() {
  Ball b;
  qdstar::eos::Material gas;
  gas.name = "ideal_gas";
  gas.ideal.gamma = 5.0 / 3.0;
  b.mats.add(gas);
  const auto pts = qdstar::scene::hcp_ball(1.0, qdstar::scene::hcp_spacing(1.0, 1000));
  const double m = 1.0 / static_cast<double>(pts.size()), d = qdstar::scene::hcp_spacing(1.0, 1000);
  for (const auto& x : pts)
    b.p.push({x[0], x[1], x[2]}, {0.1 * x[0], 0.1 * x[1], 0.1 * x[2]}, m, 0.24, 0.05, d, 0);
  return b;
}
struct BallRun {
  std::int64_t passes = 0, steps = 0;
  double stale = 0;  ///< max |a_g - a_g fresh| / max |a_g fresh| at the end
};
BallRun run_ball(double reuse_drift, int steps) {
  Ball b = expanding_ball();
  qdstar::sim::Extras ex;
  ex.gravity = true;
  ex.grav.G = 1.0;
  ex.gravity_reuse_drift = reuse_drift;
  ex.softening = 0.1;  // fixed, so that a fresh Simulation at the final positions has the same pair law
  qdstar::scene::Solver solver;
  solver.scheme = qdstar::scene::Scheme::kSPH;
  qdstar::sim::Simulation<3> sim(std::move(b.p), qdstar::Domain<3>{}, b.mats, solver, 1.2, ex);
  sim.initialise();
  for (int s = 0; s < steps; ++s) sim.step(1.0, 1e-12);
  BallRun r;
  r.passes = sim.gravity_passes();
  r.steps = sim.steps();
  qdstar::sim::Extras fresh_ex = ex;
  fresh_ex.gravity_reuse_drift = 0;
  qdstar::sim::Simulation<3> fresh(sim.particles(), qdstar::Domain<3>{}, b.mats, solver, 1.2, fresh_ex);
  fresh.initialise();
  const auto& g = sim.gravity_field().a;
  const auto& f = fresh.gravity_field().a;
  double dmax = 0, amax = 0;
  for (std::size_t i = 0; i < g[0].size(); ++i) {
    double d2 = 0, a2 = 0;
    for (int k = 0; k < 3; ++k) { d2 += (g[k][i] - f[k][i]) * (g[k][i] - f[k][i]); a2 += f[k][i] * f[k][i]; }
    dmax = std::max(dmax, std::sqrt(d2));
    amax = std::max(amax, std::sqrt(a2));
  }
  r.stale = dmax / amax;
  return r;
}
}  // namespace

TEST(Settle, GravityFieldReusedWhileTheDriftIsSmall) {
  constexpr int kSteps = 40;
  // Without reuse: a pass at initialise() and one per step; the field is the fresh one (same
  // positions, same tree), to round-off of the relative opening criterion's history.
  const BallRun every = run_ball(0.0, kSteps);
  EXPECT_EQ(every.passes, kSteps + 1);
  EXPECT_LT(every.stale, 1e-3);
  // A drift no particle reaches: the field of t = 0 throughout.
  const BallRun never = run_ball(1e30, kSteps);
  EXPECT_EQ(never.passes, 1);
  // With a threshold of 0.03 R the field is refreshed some steps and reused others, and it lags by at
  // most the threshold. Bound: target and sources each moved <= 0.03 (R >= 1: the ball only expands), and
  // the gradient of a uniform ball's field is at most 4 pi G rho = 3 |a_surface|/R, so the lag error is
  // below 2 x 3 x 0.03 = 0.18 of max |a| (measured 0.11, and 0.78 for the field of t = 0).
  const BallRun some = run_ball(3e-2, kSteps);
  EXPECT_GT(some.passes, 1);
  EXPECT_LT(some.passes, kSteps + 1);
  EXPECT_LT(some.stale, 2 * 3 * 3e-2);
  EXPECT_GT(never.stale, some.stale);
  std::printf("passes %lld / %lld / %lld; stale field %.2e / %.2e / %.2e\n", static_cast<long long>(every.passes),
              static_cast<long long>(some.passes), static_cast<long long>(never.passes), every.stale, some.stale, never.stale);
}
