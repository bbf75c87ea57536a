// The remnant analysis samples of a collision (sim/remnant_history.hpp): a sample from remnant
// statistics, the hydro phase's outcome test, the vaporised fraction, and a sample's round trip through
// a checkpoint row (the keys a collision checkpoint has always had).
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "sim/remnant_history.hpp"

namespace sm = qdstar::sim;
namespace res = qdstar::results;

namespace {

res::CollisionSample at(double t, int phase, double lr, double esc, double ke) {
  res::CollisionSample s;
  s.t = t;
  s.phase = phase;
  s.largest_remnant_mass_fraction = lr;
  s.escaping_mass_fraction = esc;
  s.kinetic_energy_fraction = ke;
  return s;
}

}  // namespace

TEST(RemnantHistory, SampleOfStatistics) {
  qdstar::analysis::RemnantStats st;
  st.largest_mass = 8;
  st.second_mass = 1;
  st.escaping_mass = 2;
  st.fragments = 5;
  const auto s = sm::collision_sample(3.5, 2, st, 10, 0.25, 0.125);
  EXPECT_EQ(s.t, 3.5);
  EXPECT_EQ(s.phase, 2);
  EXPECT_EQ(s.largest_remnant_mass_fraction, 0.8);
  EXPECT_EQ(s.second_remnant_mass_fraction, 0.1);
  EXPECT_EQ(s.escaping_mass_fraction, 0.2);
  EXPECT_EQ(s.fragments, 5);
  EXPECT_EQ(s.vaporised_mass_fraction, 0.25);
  EXPECT_EQ(s.kinetic_energy_fraction, 0.125);
}

TEST(RemnantHistory, OutcomeSteadyOverTheWindow) {
  // Samples every 0.25 of a 1 s window: steady to 1% (M_lr, escaping mass, kinetic energy).
  std::vector<res::CollisionSample> h = {at(0, 1, 0.5, 0.5, 0.9), at(1, 1, 0.9, 0.1, 0.5), at(1.25, 1, 0.901, 0.1, 0.501),
                                         at(1.5, 1, 0.902, 0.101, 0.502), at(1.75, 1, 0.903, 0.1, 0.503),
                                         at(2, 1, 0.904, 0.1, 0.504)};
  EXPECT_TRUE(sm::outcome_steady(h, 2, 1, 0.01, 4));
  EXPECT_FALSE(sm::outcome_steady(h, 2, 1, 0.01, 6));  // too few samples in the window
  // The kinetic energy moving by more than 1% of its mean keeps the phase open.
  h.push_back(at(2.25, 1, 0.904, 0.1, 0.52));
  EXPECT_FALSE(sm::outcome_steady(h, 2.25, 1, 0.01, 4));
  // Gravity-phase samples do not count.
  std::vector<res::CollisionSample> g = {at(1, 2, 0.9, 0.1, 0.5), at(1.5, 2, 0.9, 0.1, 0.5), at(2, 2, 0.9, 0.1, 0.5),
                                         at(2.5, 2, 0.9, 0.1, 0.5)};
  EXPECT_FALSE(sm::outcome_steady(g, 2.5, 2, 0.01, 4));
}

TEST(RemnantHistory, VapourFractionByMass) {
  qdstar::eos::Material m;
  ASSERT_TRUE(qdstar::eos::named_material("basalt", m));
  qdstar::eos::MaterialTable mats;
  mats.add(m);
  qdstar::Particles<3> p;
  const auto& t = m.till;
  p.push({0, 0, 0}, {0, 0, 0}, 1, t.rho0, 0, 1, 0);                            // cold
  p.push({1, 0, 0}, {0, 0, 0}, 1, t.rho0, t.u_cv * 2, 1, 0);                   // fully vaporised
  p.push({2, 0, 0}, {0, 0, 0}, 2, t.rho0, 0.5 * (t.u_iv + t.u_cv), 1, 0);      // half
  EXPECT_DOUBLE_EQ(sm::vapour_fraction(p, mats), (0 + 1 + 2 * 0.5) / 4);
}

TEST(RemnantHistory, CheckpointRowRoundTrips) {
  res::CollisionSample s = at(12.5, 2, 0.875, 0.125, 0.0625);
  s.second_remnant_mass_fraction = 0.03125;
  s.vaporised_mass_fraction = 1e-3;
  s.fragments = 17;
  const auto row = sm::checkpoint_row(s);
  EXPECT_EQ(row.size(), 8u);
  EXPECT_EQ(row.at("phase"), 2.0);
  EXPECT_EQ(row.at("fragments"), 17.0);
  EXPECT_TRUE(sm::sample_of_row(row) == s);
  auto missing = row;
  missing.erase("kinetic_energy_fraction");
  EXPECT_THROW((void)sm::sample_of_row(missing), qdstar::NumericalFailure);
}
