// Two-particle tests of the standard SPH pair (sph::sph_pair, sph::monaghan_pi; seed eqs. 3, 4, 7;
// Monaghan 1992; docs/physics.md section 5 "Standard SPH"), against the formulas written out here.
#include <gtest/gtest.h>

#include <cmath>

#include "sph/kernel.hpp"
#include "sph/sph_pair.hpp"

namespace qdstar {
namespace {

sph::SphSide<1> side(double v, double rho, double p, double c, double h) {
  sph::SphSide<1> s;
  s.v[0] = v;
  s.rho = rho;
  s.p = p;
  s.c = c;
  s.h = h;
  return s;
}

// Wendland C2 in 1D, (1/r) dW/dr = sigma/h^3 (-3 (1 - q/2)^2) with sigma = 5/8
// (docs/physics.md section 2, kernels).
double wendland_1d_dw_over_r(double r, double h) {
  const double q = r / h, t = 1 - q / 2;
  return q < 2 ? 5.0 / 8.0 / (h * h * h) * (-3 * t * t) : 0.0;
}

TEST(SphPair, AtRestAndRecedingHaveNoViscosity) {
  const sph::SphOptions o;
  const auto i = side(0, 1.2, 2.0, 1.5, 0.02), j = side(0, 0.8, 1.0, 1.3, 0.025);
  const double d = 0.015;
  const auto t = sph::sph_pair<1>(i, j, Vec<1>{d}, d * d, o);
  ASSERT_NE(t.gw, 0.0);
  EXPECT_NEAR(t.gw, 0.5 * (wendland_1d_dw_over_r(d, 0.02) + wendland_1d_dw_over_r(d, 0.025)), 1e-12 * std::abs(t.gw));
  EXPECT_DOUBLE_EQ(t.F, 2.0 / (1.2 * 1.2) + 1.0 / (0.8 * 0.8));
  EXPECT_EQ(t.w, 0.0);
  // Receding (i on the right moving right): Pi = 0.
  const auto r = sph::sph_pair<1>(side(0.3, 1.2, 2.0, 1.5, 0.02), j, Vec<1>{d}, d * d, o);
  EXPECT_DOUBLE_EQ(r.F, t.F);
  EXPECT_EQ(sph::monaghan_pi(0.1, d * d, 0.02, 1.0, 1.0, o), 0.0);
}

TEST(SphPair, ApproachingPairGetsMonaghanViscosity) {
  sph::SphOptions o;
  o.alpha = 1.0;
  o.beta = 2.0;
  const double d = 0.015, U = 0.4;
  const auto i = side(-U, 1.0, 1.0, 1.2, 0.02), j = side(U, 1.0, 1.0, 1.2, 0.02);
  const auto t = sph::sph_pair<1>(i, j, Vec<1>{d}, d * d, o);
  const double vr = -2 * U * d, h = 0.02, mu = h * vr / (d * d + 0.01 * h * h);
  const double pi = (-1.0 * 1.2 * mu + 2.0 * mu * mu) / 1.0;
  EXPECT_GT(pi, 0.0);  // viscous pressure: the pair is pushed apart harder
  EXPECT_NEAR(t.F, 2.0 + pi, 1e-14 * (2.0 + pi));
  EXPECT_DOUBLE_EQ(t.w, -2 * U);
}

TEST(SphPair, OutsideBothKernels) {
  const auto i = side(0, 1, 1, 1, 0.01), j = side(0, 1, 1, 1, 0.009);
  const double d = 0.0201;
  EXPECT_EQ(sph::sph_pair<1>(i, j, Vec<1>{d}, d * d, sph::SphOptions{}).gw, 0.0);
}

}  // namespace
}  // namespace qdstar
