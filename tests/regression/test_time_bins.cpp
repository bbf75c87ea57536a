// Individual time steps (docs/physics.md section 6b) against the global step: the same scene run
// with solver.time_bins = 0 and > 0 must give the same answer to the stated tolerance with fewer
// particle-updates. Saitoh & Makino's (2009) point explosion in a cold medium, with a step contrast
// of about 2^10, shows what goes wrong without their limiter and that with it the result holds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <utility>
#include <vector>

#include "sim/run.hpp"

namespace qdstar {
namespace {

struct Last : sim::Observer {
  sim::Snapshot snap;
  void on_snapshot(const sim::Snapshot& s) override { snap = s; }
};

struct Outcome {
  sim::Result r;
  sim::Snapshot last;
};

/// Mass-weighted mean speed of the particles, a measure of how much of the blast reached the medium.
double mean_speed(const sim::Snapshot& s) {
  const auto& v = s.values<double>("Velocities");
  double sum = 0;
  for (std::size_t i = 0; i < s.particles(); ++i)
    sum += std::sqrt(v[3 * i] * v[3 * i] + v[3 * i + 1] * v[3 * i + 1] + v[3 * i + 2] * v[3 * i + 2]);
  return sum / static_cast<double>(s.particles());
}

Outcome run_scene(const scene::Scene& s) {
  Last obs;
  Outcome out{sim::run(s, obs), {}};
  out.last = obs.snap;
  const sim::Result& r = out.r;
  const sim::L1Error l1 = r.l1.value_or(sim::L1Error{});
  std::printf("[%s bins=%d limiter=%d] ok=%d steps=%lld updates=%lld (N x steps = %lld) wall=%.2fs L1 rho=%.4g v=%.4g "
              "p=%.4g dE=%.2e %s\n",
              s.name.c_str(), s.solver.time_bins, s.solver.time_bin_limiter ? 1 : 0, r.ok,
              static_cast<long long>(r.steps), static_cast<long long>(r.particle_updates),
              static_cast<long long>(r.steps * r.particles), r.wall_seconds, l1.density, l1.velocity, l1.pressure,
              r.energy_relative_error, r.error.c_str());
  if (const auto* h = r.get<results::HydroResult>(); h && h->shock_radius)
    std::printf("    shock_radius = %.6g (exact %.6g), peak density %.4g, mean speed %.4g\n", *h->shock_radius,
                h->shock_radius_exact.value_or(0), h->peak_density.value_or(0), mean_speed(out.last));
  return out;
}

scene::Scene sedov(int n, int bins, bool limiter = true) {
  scene::Scene s;
  s.name = "sedov3d";
  s.dimension = 3;
  s.t_end = 0.05;
  s.problem = scene::Sedov{n, 5.0 / 3.0, 1.0};
  s.solver.time_bins = bins;
  s.solver.time_bin_limiter = limiter;
  return s;
}

/// sedov(20, bins, limiter), run once per process: both Sedov tests read the same runs.
const Outcome& sedov20(int bins, bool limiter = true) {
  static std::map<std::pair<int, bool>, Outcome> runs;
  const auto key = std::make_pair(bins, limiter);
  auto it = runs.find(key);
  if (it == runs.end()) it = runs.emplace(key, run_scene(sedov(20, bins, limiter))).first;
  return it->second;
}

double shock_radius(const Outcome& r) { return r.r.get<results::HydroResult>()->shock_radius.value(); }

// The Sedov blast (background pressure 1e-5 of the blast's: steps differ by about 2^9 between the
// centre and the medium) on 20^3 particles, bins up to 2^10.
TEST(TimeBins, SedovMatchesTheGlobalStep) {
  const Outcome &g = sedov20(0), &b = sedov20(10);
  ASSERT_TRUE(g.r.ok) << g.r.error;
  ASSERT_TRUE(b.r.ok) << b.r.error;
  EXPECT_NEAR(shock_radius(b), shock_radius(g), 0.01 * shock_radius(g));
  EXPECT_NEAR(b.r.l1->density, g.r.l1->density, 0.05 * g.r.l1->density);
  // Energy: the global step conserves it to round-off; individual steps exchange pair work between
  // particles refreshed at different times (docs/physics.md section 6b).
  // Measured 1.4e-3 (steps 2^9 apart at the start).
  EXPECT_LT(g.r.energy_relative_error, 1e-10);
  EXPECT_LT(b.r.energy_relative_error, 2e-3);
  EXPECT_LT(b.r.particle_updates, g.r.particle_updates / 2);  // measured 238,278 against 544,000
}

// Saitoh & Makino 2009: without the limiter the cold medium's particles sleep through the shock's
// arrival (steps up to 2^9 longer than the blast's), so the blast's work on them is done by one side
// of each pair only: the energy is not conserved and the medium is set moving too late. With the
// limiter (and the wake-up) neither happens. Measured at 20^3: energy error 2.4e-2 without, 1.4e-3
// with; mean speed 6.6% below the global step's without, 0.2% with.
TEST(TimeBins, SaitohMakinoPointExplosionNeedsTheLimiter) {
  const Outcome &g = sedov20(0), &with = sedov20(10, true), &without = sedov20(10, false);
  ASSERT_TRUE(g.r.ok && with.r.ok) << g.r.error << with.r.error;
  const double e_with = with.r.energy_relative_error, v_g = mean_speed(g.last);
  EXPECT_LT(e_with, 2e-3);
  EXPECT_NEAR(mean_speed(with.last), v_g, 0.005 * v_g);
  // Without: the run fails (a negative energy, a step below the minimum) or ends wrong.
  if (without.r.ok) {
    EXPECT_GT(without.r.energy_relative_error, 10 * e_with);
    EXPECT_GT(std::abs(mean_speed(without.last) - v_g), 0.03 * v_g);
  }
}

scene::Scene sod(int dimension, int bins) {
  scene::Scene s;
  s.name = dimension == 1 ? "sod" : "sod3d";
  s.dimension = dimension;
  s.t_end = 0.2;
  scene::ShockTube t;
  t.left = {1.0, 0.0, 1.0, {}};
  t.right = {0.125, 0.0, 0.1, {}};
  if (dimension == 1) {
    t.gamma = 1.4;
    t.particles = 400;
  } else {
    t.gamma = 5.0 / 3.0;
    t.interface = 1.0;
    t.length = 2.0;
    t.periodic = true;
    t.particles = 48;
  }
  s.problem = t;
  s.solver.time_bins = bins;
  return s;
}

void expect_l1_within(const Outcome& b, const Outcome& g, double rel) {
  ASSERT_TRUE(g.r.ok) << g.r.error;
  ASSERT_TRUE(b.r.ok) << b.r.error;
  EXPECT_LT(b.r.l1->density, (1 + rel) * g.r.l1->density);
  EXPECT_LT(b.r.l1->velocity, (1 + rel) * g.r.l1->velocity);
  EXPECT_LT(b.r.l1->pressure, (1 + rel) * g.r.l1->pressure);
}

TEST(TimeBins, Sod1dWithinFivePercentOfTheGlobalStep) {
  expect_l1_within(run_scene(sod(1, 4)), run_scene(sod(1, 0)), 0.05);
}

TEST(TimeBins, Sod3dWithinFivePercentOfTheGlobalStep) {
  expect_l1_within(run_scene(sod(3, 4)), run_scene(sod(3, 0)), 0.05);
}

/// L1 distance between two 1D profiles of `field` (sorted by x; b interpolated at a's positions),
/// relative to the L1 norm of a's.
double profile_distance(const sim::Snapshot& a, const sim::Snapshot& b, const char* field) {
  auto profile = [&](const sim::Snapshot& s) {
    std::vector<std::pair<double, double>> xf;
    const auto &x = s.values<double>("Coordinates"), &f = s.values<double>(field);
    for (std::size_t i = 0; i < s.particles(); ++i) xf.push_back({x[3 * i], f[i]});
    std::sort(xf.begin(), xf.end());
    return xf;
  };
  const auto pa = profile(a), pb = profile(b);
  double diff = 0, norm = 0;
  std::size_t k = 0;
  for (const auto& [x, fa] : pa) {
    while (k + 2 < pb.size() && pb[k + 1].first < x) ++k;
    const auto& [x0, f0] = pb[k];
    const auto& [x1, f1] = pb[k + 1];
    const double w = x1 > x0 ? std::clamp((x - x0) / (x1 - x0), 0.0, 1.0) : 0.0;
    diff += std::abs(f0 + w * (f1 - f0) - fa);
    norm += std::abs(fa);
  }
  return diff / norm;
}

// The Tillotson basalt tube (tests/regression/test_tillotson_tube.cpp): the shocked basalt's steps
// are shorter than the unshocked slabs'.
TEST(TimeBins, TillotsonTubeWithinFivePercentOfTheGlobalStep) {
  auto tube = [](int bins) {
    scene::Scene s;
    s.name = "basalt_tube";
    s.dimension = 1;
    s.t_end = 5e-5;
    scene::ShockTube t;
    t.material = "basalt";
    t.left = {2700, 2000, {}, 0.0};
    t.right = {2700, 0, {}, 0.0};
    t.particles = 800;
    s.problem = t;
    s.solver.time_bins = bins;
    return s;
  };
  const Outcome g = run_scene(tube(0)), b = run_scene(tube(4));
  ASSERT_TRUE(g.r.ok) << g.r.error;
  ASSERT_TRUE(b.r.ok) << b.r.error;
  const double dp = profile_distance(g.last, b.last, "Pressure");
  const double drho = profile_distance(g.last, b.last, "Density");
  std::printf("    basalt tube: L1(P) distance %.3g, L1(rho) distance %.3g of the global step's\n", dp, drho);
  EXPECT_LT(dp, 0.05);
  EXPECT_LT(drho, 0.05);
}

}  // namespace
}  // namespace qdstar
