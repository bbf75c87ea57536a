// The gravity-only phase of a collision (sim/gravity_phase.hpp): point masses that touch merge when
// bound at contact, conserving mass and momentum, and pass when faster; unbound receding clumps leave
// the dynamics; kick-drift-kick keeps a circular two-body orbit; the phase's checkpoint round-trips;
// M_lr convergence needs one dynamical time and a steady mass.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/gravity_phase.hpp"

namespace sm = qdstar::sim;

namespace {

constexpr double kG = 6.674e-11;

/// Active clumps at x (m) with velocity v (m/s), mass m (kg) and radius r (m).
sm::Clumps clumps(std::initializer_list<std::array<double, 8>> rows) {
  sm::Clumps c;
  for (const auto& r : rows) {
    c.p.push({r[0], r[1], r[2]}, {r[3], r[4], r[5]}, r[6], 0, 0, r[7], 0);
    c.active.push_back(1);
  }
  return c;
}

double momentum_x(const sm::Clumps& c) {
  double s = 0;
  for (std::size_t i = 0; i < c.p.size(); ++i) s += c.p.m[i] * c.p.v[0][i];
  return s;
}

}  // namespace

TEST(GravityPhase, BoundTouchingClumpsMergeConservingMassAndMomentum) {
  // Clumps of 1e15 and 3e15 kg, radius 500 m, 400 m apart, closing at 0.1 m/s: v^2/2 = 0.005 < G M / r.
  // (The contact search reaches max(r_i, r_j), not r_i + r_j: the neighbour tree's symmetric query.)
  auto c = clumps({{0, 0, 0, 0.05, 0, 0, 1e15, 500}, {400, 0, 0, -0.05, 0, 0, 3e15, 500}});
  const double p0 = momentum_x(c);
  EXPECT_EQ(sm::merge_touching(c, kG), 1);
  ASSERT_EQ(c.p.size(), 1u);
  EXPECT_DOUBLE_EQ(c.p.m[0], 4e15);
  EXPECT_NEAR(momentum_x(c), p0, 1e-12 * 4e15);
  EXPECT_DOUBLE_EQ(c.p.x[0][0], 300);  // centre of mass
  EXPECT_NEAR(c.p.h[0], std::cbrt(2 * 500.0 * 500 * 500), 1e-9);
}

TEST(GravityPhase, FastOrDistantClumpsPass) {
  // Touching but at 100 m/s: v^2/2 = 5000 > G M / r.
  auto fast = clumps({{0, 0, 0, 50, 0, 0, 1e15, 500}, {400, 0, 0, -50, 0, 0, 1e15, 500}});
  EXPECT_EQ(sm::merge_touching(fast, kG), 0);
  EXPECT_EQ(fast.p.size(), 2u);
  auto apart = clumps({{0, 0, 0, 0, 0, 0, 1e15, 500}, {1200, 0, 0, 0, 0, 0, 1e15, 500}});
  EXPECT_EQ(sm::merge_touching(apart, kG), 0);
}

TEST(GravityPhase, UnboundRecedingClumpsAreDropped) {
  // The heaviest at the origin; one clump receding fast beyond 2 R, one falling in, one bound and slow.
  auto c = clumps({{0, 0, 0, 0, 0, 0, 1e18, 1000},
                   {5000, 0, 0, 200, 0, 0, 1e12, 10},     // v^2/2 = 2e4 > G M / d = 1.3e4
                   {0, 5000, 0, 0, -200, 0, 1e12, 10},
                   {0, 0, 5000, 0, 0, 0.01, 1e12, 10}});
  EXPECT_EQ(sm::drop_receding(c, kG), 1u);
  EXPECT_EQ(c.active[1], 0);
  EXPECT_EQ(c.active[2], 1);
  EXPECT_EQ(c.active[3], 1);
}

TEST(GravityPhase, KickDriftKickKeepsACircularOrbit) {
  // A light clump on a circular orbit of radius a around a heavy one: after one period it is back
  // within 1% of a of its start, and the radius never moves by more than 1%.
  const double M = 1e18, a = 1e5, v = std::sqrt(kG * M / a);
  sm::GravityPhase g;
  g.cl = clumps({{0, 0, 0, 0, 0, 0, M, 100}, {a, 0, 0, 0, v, 0, 1, 1000}});
  qdstar::gravity::Options go;
  go.G = kG;
  sm::clump_gravity(g.cl, go, g.f);
  const double period = 2 * std::numbers::pi * a / v, t_dyn = period;
  g.next_an = 1e300;
  double r_dev = 0;
  while (g.t < period * (1 - 1e-12)) {
    sm::gravity_step(g, go, t_dyn, period);
    const double dx = g.cl.p.x[0][1] - g.cl.p.x[0][0], dy = g.cl.p.x[1][1] - g.cl.p.x[1][0];
    r_dev = std::max(r_dev, std::abs(std::hypot(dx, dy) - a) / a);
  }
  EXPECT_LT(r_dev, 0.01);
  EXPECT_NEAR(g.cl.p.x[0][1], a, 0.01 * a);
  EXPECT_NEAR(g.cl.p.x[1][1], 0, 0.01 * a);
  EXPECT_GT(g.steps, 100);
}

TEST(GravityPhase, CheckpointRoundTrips) {
  sm::GravityPhase g;
  g.cl = clumps({{1, 2, 3, 4, 5, 6, 7, 8}, {9, 10, 11, 12, 13, 14, 15, 16}});
  g.cl.active[1] = 0;
  for (int k = 0; k < 3; ++k) g.f.a[k] = {0.5 + k, -0.5 - k};
  g.f.phi = {-1, -2};
  g.t = 12.5;
  g.next_an = 13;
  g.clumps0 = 5;
  g.dropped = 1;
  g.merges = 3;
  g.steps = 42;
  g.mlr = {{10, 1e15}, {12.5, 1.1e15}};
  qdstar::sim::Checkpoint cp;
  g.save(cp);
  const auto b = sm::GravityPhase::restore(cp);
  EXPECT_EQ(b.cl.p.x[2], g.cl.p.x[2]);
  EXPECT_EQ(b.cl.p.h, g.cl.p.h);
  EXPECT_EQ(b.cl.active, g.cl.active);
  EXPECT_EQ(b.f.a[2], g.f.a[2]);
  EXPECT_EQ(b.f.phi, g.f.phi);
  EXPECT_EQ(b.t, g.t);
  EXPECT_EQ(b.next_an, g.next_an);
  EXPECT_EQ(b.clumps0, g.clumps0);
  EXPECT_EQ(b.dropped, g.dropped);
  EXPECT_EQ(b.merges, g.merges);
  EXPECT_EQ(b.steps, g.steps);
  EXPECT_EQ(b.mlr, g.mlr);
}

TEST(GravityPhase, LargestMassSteadyNeedsOneDynamicalTimeAndASteadyMass) {
  const std::vector<std::pair<double, double>> steady = {{0, 1.0}, {0.6, 1.0}, {0.8, 1.001}, {1.0, 1.002}};
  EXPECT_FALSE(sm::largest_mass_steady(steady, 0.9, 0, 1, 1.002, 0.005));  // before one t_dyn
  EXPECT_TRUE(sm::largest_mass_steady(steady, 1.0, 0, 1, 1.002, 0.005));
  const std::vector<std::pair<double, double>> growing = {{0, 1.0}, {0.6, 1.0}, {0.8, 1.004}, {1.0, 1.01}};
  EXPECT_FALSE(sm::largest_mass_steady(growing, 1.0, 0, 1, 1.01, 0.005));
  // Only the last half dynamical time counts: the jump at t = 0.4 is outside it.
  const std::vector<std::pair<double, double>> jumped = {{0, 0.5}, {0.4, 1.0}, {0.6, 1.0}, {1.0, 1.0}};
  EXPECT_TRUE(sm::largest_mass_steady(jumped, 1.0, 0, 1, 1.0, 0.005));
}
