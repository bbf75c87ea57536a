// Tests of engine/analysis/line_fit and qdstar_curve: the least-squares line against exact lines and a
// hand-computed residual, the BA99 gravity-regime fit recovering an exact power law, and the sampled
// reference laws against the laws themselves.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "analysis/line_fit.hpp"
#include "analysis/qdstar_curve.hpp"
#include "analysis/scaling.hpp"
#include "core/error.hpp"

namespace qdstar::analysis {
namespace {

TEST(ParabolaPeak, RecoversTheVertexOfAParabola) {
  // y = 3 - 2 (x - 0.3)^2 sampled at -1, 0, 1: vertex at 0.3.
  auto y = [](double x) { return 3.0 - 2.0 * (x - 0.3) * (x - 0.3); };
  EXPECT_NEAR(analysis::parabola_peak_offset(y(-1), y(0), y(1)), 0.3, 1e-14);
  EXPECT_NEAR(analysis::parabola_peak_offset(y(1), y(0), y(-1)), -0.3, 1e-14);
  EXPECT_EQ(analysis::parabola_peak_offset(1, 2, 1), 0.0);
  EXPECT_EQ(analysis::parabola_peak_offset(1, 1, 5), 0.0);   // not a maximum
  EXPECT_EQ(analysis::parabola_peak_offset(0, 1, 1.5), 0.5);  // vertex outside: clamped
}

TEST(LineFit, RecoversAnExactLine) {
  const Line L = least_squares({1, 2, 4, 7}, {1.5, 3.5, 7.5, 13.5});  // y = 2 x - 0.5
  ASSERT_TRUE(L.valid);
  EXPECT_NEAR(L.b, 2.0, 1e-14);
  EXPECT_NEAR(L.a, -0.5, 1e-14);
  EXPECT_NEAR(L.xbar, 3.5, 1e-15);
  EXPECT_NEAR(L.sxx, 21.0, 1e-13);  // (2.5^2 + 1.5^2 + 0.5^2 + 3.5^2)
  EXPECT_NEAR(L.ssr, 0.0, 1e-24);
  EXPECT_NEAR(L.s2, 0.0, 1e-24);
}

TEST(LineFit, ResidualVarianceOfThreePoints) {
  // (0,0), (1,1), (2,0): b = 0, a = 1/3, residuals -1/3, 2/3, -1/3: SSR = 2/3, s2 = SSR/(n-2) = 2/3.
  const Line L = least_squares({0, 1, 2}, {0, 1, 0});
  ASSERT_TRUE(L.valid);
  EXPECT_NEAR(L.b, 0.0, 1e-15);
  EXPECT_NEAR(L.a, 1.0 / 3, 1e-15);
  EXPECT_NEAR(L.ssr, 2.0 / 3, 1e-15);
  EXPECT_NEAR(L.s2, 2.0 / 3, 1e-15);
}

TEST(LineFit, DegenerateInputIsNotValid) {
  EXPECT_FALSE(least_squares({1}, {2}).valid);
  EXPECT_FALSE(least_squares({3, 3, 3}, {1, 2, 3}).valid);  // no spread in x
  EXPECT_FALSE(least_squares({1, 2}, {1}).valid);           // lengths differ
  const Line two = least_squares({0, 1}, {1, 3});
  ASSERT_TRUE(two.valid);
  EXPECT_TRUE(std::isnan(two.s2));  // no residual degree of freedom
}

TEST(Ba99GravityFit, RecoversAnExactPowerLaw) {
  // Exact data Q = B rho0 (R / 1 cm)^b: the fit returns B and b to round-off, with no residual.
  const double B = 2.5e-5, b = 1.36, rho0 = 2700;
  std::vector<double> radius{3e3, 1e4, 3e4, 1e5}, q;
  for (double r : radius) q.push_back(B * rho0 * std::pow(r / 0.01, b));
  const Ba99GravityFit f = ba99_gravity_fit(radius, q, rho0);
  ASSERT_TRUE(f.valid);
  EXPECT_EQ(f.points, 4u);
  EXPECT_NEAR(f.b, b, 1e-12);
  EXPECT_NEAR(f.B / B, 1.0, 1e-10);
  EXPECT_NEAR(f.rms_log_residual, 0.0, 1e-12);
  EXPECT_NEAR(f.b_uncertainty, 0.0, 1e-10);
  EXPECT_EQ(f.rho0, rho0);
}

TEST(Ba99GravityFit, NeedsTwoDistinctRadiiAndADensity) {
  EXPECT_FALSE(ba99_gravity_fit({1e4, 1e4}, {1e3, 2e3}, 2700).valid);
  EXPECT_FALSE(ba99_gravity_fit({1e4, 1e5}, {1e3, 1e4}, 0).valid);
  EXPECT_FALSE(ba99_gravity_fit({1e4, 1e5}, {1e3, -1}, 2700).valid);  // a non-positive Q_D* is left out
  const Ba99GravityFit two = ba99_gravity_fit({1e4, 1e5}, {1e3, 1e4}, 2700);
  ASSERT_TRUE(two.valid);
  EXPECT_NEAR(two.b, 1.0, 1e-12);
  EXPECT_TRUE(std::isnan(two.b_uncertainty));
}

TEST(ReferenceLaws, SampleTheLawsTwentyPerDecade) {
  const auto laws = reference_laws(2700, 3000, 45, 1e6);
  ASSERT_EQ(laws.size(), 4u);
  const double angle = 45 * std::numbers::pi / 180;
  for (const auto& law : laws) {
    ASSERT_EQ(law.target_radius.size(), 161u) << law.label;  // 8 decades from 1 cm to 1000 km, both ends
    ASSERT_EQ(law.qdstar.size(), 161u);
    EXPECT_NEAR(law.target_radius[20] / law.target_radius[0], 10.0, 1e-12);
  }
  for (std::size_t i = 0; i < 161; i += 40) {
    const double r = laws[0].target_radius[i];
    EXPECT_EQ(laws[0].qdstar[i], ba99_qdstar(r, 2700, kBa99Basalt3kms));
    EXPECT_EQ(laws[1].qdstar[i], ba99_qdstar(r, 2700, kBa99Basalt5kms));
    for (int k : {2, 3}) {
      const auto [c_star, mubar] = k == 2 ? std::pair{1.9, 0.36} : std::pair{5.0, 0.37};
      if (std::isnan(laws[k].qdstar[i]))  // no impactor up to the target's mass halves it
        EXPECT_THROW(ls12_qdstar_target(r, 2700, 3000, angle, c_star, mubar), InvalidInput) << r;
      else
        EXPECT_EQ(laws[k].qdstar[i], ls12_qdstar_target(r, 2700, 3000, angle, c_star, mubar)) << r;
    }
  }
  EXPECT_EQ(laws[0].style, "ba99");
  EXPECT_EQ(laws[2].style, "ls12");
  EXPECT_EQ(reference_laws(0, 3000, 45, 1e6).size(), 2u);  // no density: no LS12
}

TEST(NextLowerResolution, TheMostParticlesBelowOnTheSameTarget) {
  // Radii 1e4 (three resolutions, two at 2e4), 1e5 (one), and 1e4 with another impactor material.
  const std::vector<double> radius{1e4, 1e4, 1e4, 1e5, 1e4 * (1 + 1e-9), 1e4, 1e4};
  const std::vector<long long> n{5000, 20000, 100000, 5000, 20000, 1000, 2000};
  const std::vector<std::string> group{"basalt", "basalt", "basalt", "basalt", "basalt", "ice", "basalt"};
  const std::vector<long> lower = next_lower_resolution(radius, n, group);
  ASSERT_EQ(lower.size(), radius.size());
  EXPECT_EQ(lower[0], 6);   // 5000 <- 2000 (the ice impactor's 1000 is another target)
  EXPECT_EQ(lower[1], 0);   // 20000 <- 5000
  EXPECT_EQ(lower[2], 4);   // 100000 <- the last of the two 20000 (radius equal within 1e-6)
  EXPECT_EQ(lower[3], -1);  // the only 100 km point
  EXPECT_EQ(lower[4], 0);
  EXPECT_EQ(lower[5], -1);  // the only ice-impactor point
  EXPECT_EQ(lower[6], -1);  // the lowest basalt resolution
  EXPECT_EQ(next_lower_resolution(radius, n, group, 0.0)[2], 1);  // exact radii: the 1e4 (1 + 1e-9) is another target
}

}  // namespace
}  // namespace qdstar::analysis
