// Tests for engine/analysis/evrard_reference: the 1D Lagrangian Evrard collapse conserves energy to
// the fixed-point residual, starts at the continuum energy, converges with the number of shells, and
// reproduces the energy extremes of independent 1D solutions.
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/evrard_reference.hpp"
#include "core/error.hpp"

namespace qdstar::analysis {
namespace {

struct Extremes {
  double k = 0, tk = 0, th = 0, tth = 0, w = 0, tw = 0;
};

Extremes extremes(const EvrardReference& r) {
  Extremes e;
  for (const auto& s : r.energy) {
    if (s.kinetic > e.k) { e.k = s.kinetic; e.tk = s.t; }
    if (s.thermal > e.th) { e.th = s.thermal; e.tth = s.t; }
    if (s.potential < e.w) { e.w = s.potential; e.tw = s.t; }
  }
  return e;
}

TEST(EvrardReference, ConservesEnergyAndConvergesWithShells) {
  const auto lo = evrard_reference(500, {0.8}, 1.5, 0.01);
  const auto hi = evrard_reference(1000, {0.8}, 1.5, 0.01);
  // Continuum: W = -2/3 (M(r) = r^2), U = 0.05: E = -0.61667; the shells' W differs by O(1/N^2).
  EXPECT_NEAR(hi.energy.front().total(), -2.0 / 3.0 + 0.05, 1e-4);
  EXPECT_LT(hi.energy_relative_error, 1e-8);
  EXPECT_LT(lo.energy_relative_error, 1e-8);
  ASSERT_EQ(hi.profiles.size(), 1u);
  EXPECT_NEAR(hi.profiles[0].t, 0.8, 1e-12);
  // The profile outside the core (r in [0.2, 0.8]: pre-shock infall at t = 0.8) agrees between the
  // two resolutions to 1% in rho and v.
  for (double x = 0.2; x <= 0.8; x += 0.1) {
    const auto& a = lo.profiles[0];
    const auto& b = hi.profiles[0];
    EXPECT_NEAR(a.at(a.rho, x) / b.at(b.rho, x), 1.0, 0.01) << "r = " << x;
    EXPECT_NEAR(a.at(a.v, x) / b.at(b.v, x), 1.0, 0.01) << "r = " << x;
  }
  // Energy extremes of independent 1D Lagrangian solutions matched to HydroCode1D (the reference
  // profile of the SWIFT code): E_kin max 0.450 at t = 0.88, E_th max 1.758 at t = 1.07, E_pot min
  // -2.543 at t = 1.05. 1000 shells and samples every 0.01 land within 0.5% and 0.01 in time.
  const Extremes e = extremes(hi);
  EXPECT_NEAR(e.k, 0.450, 0.005 * 0.450);
  EXPECT_NEAR(e.th, 1.758, 0.005 * 1.758);
  EXPECT_NEAR(e.w, -2.543, 0.005 * 2.543);
  EXPECT_NEAR(e.tk, 0.88, 0.011);
  EXPECT_NEAR(e.tth, 1.07, 0.011);
  EXPECT_NEAR(e.tw, 1.05, 0.011);
  // The infall inside the shock at t = 0.8: a post-shock core (v ~ 0) within r ~ 0.1, free fall outside.
  const auto& p = hi.profiles[0];
  EXPECT_GT(p.at(p.v, 0.05), -0.2);
  EXPECT_LT(p.at(p.v, 0.2), -1.2);
}

TEST(EvrardReference, RejectsBadArguments) {
  EXPECT_THROW(evrard_reference(10, {0.8}, 1.0), InvalidInput);
  EXPECT_THROW(evrard_reference(500, {-1.0}, 1.0), InvalidInput);
  EXPECT_THROW(evrard_reference(500, {0.8}, 1.0, 0.0), InvalidInput);
  EXPECT_THROW(evrard_reference(500, {0.8}, std::nan("")), InvalidInput);
}

}  // namespace
}  // namespace qdstar::analysis
