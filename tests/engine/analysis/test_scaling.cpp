// Tests for engine/analysis/scaling: the evaluated BA99 and LS12 numbers (BA99 basalt Q_D* at 1-100 km, an
// LS12 worked example at 100 km), the closed forms at special points (R = 1 cm, g = 1, head-on,
// Q_R = Q*), the continuity of the universal law, and the consistency of ls12_qdstar_target with the
// law it inverts.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "analysis/scaling.hpp"
#include "core/error.hpp"
#include "gravity/gravity.hpp"

namespace qdstar::analysis {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kBasaltRho = 2700.0;  // kg/m^3: the density that reproduces the quoted numbers

double sphere_mass(double r, double rho) { return 4.0 / 3.0 * kPi * rho * r * r * r; }

// Quoted to 3 significant digits: the tolerance is half a unit of the last quoted digit.
void expect_quoted(double got, double quoted, double last_digit) { EXPECT_NEAR(got, quoted, 0.5 * last_digit); }

TEST(Ba99, EvaluatedValuesAtBasaltDensity) {
  expect_quoted(ba99_qdstar(1e3, kBasaltRho, kBa99Basalt3kms), 555, 1);
  expect_quoted(ba99_qdstar(1e3, kBasaltRho, kBa99Basalt5kms), 994, 1);
  expect_quoted(ba99_qdstar(1e4, kBasaltRho, kBa99Basalt3kms), 1.17e4, 100);
  expect_quoted(ba99_qdstar(1e4, kBasaltRho, kBa99Basalt5kms), 1.96e4, 100);
  expect_quoted(ba99_qdstar(1e5, kBasaltRho, kBa99Basalt3kms), 2.68e5, 1e3);
  expect_quoted(ba99_qdstar(1e5, kBasaltRho, kBa99Basalt5kms), 4.47e5, 1e3);
  // rho = 3000 kg/m^3 would not reproduce them (612 J/kg at 1 km, 3 km/s).
  EXPECT_GT(ba99_qdstar(1e3, 3000.0, kBa99Basalt3kms), 556.0);
}

TEST(Ba99, ClosedFormAtOneCentimetre) {
  // (R/1 cm)^a = 1: Q_D* = (Q0 + B rho_cgs) erg/g.
  EXPECT_DOUBLE_EQ(ba99_qdstar(0.01, kBasaltRho, kBa99Basalt3kms), (3.5e7 + 0.3 * 2.7) * 1e-4);
  EXPECT_THROW(ba99_qdstar(-1.0, kBasaltRho, kBa99Basalt3kms), InvalidInput);
}

TEST(Definitions, SpecificImpactEnergies) {
  EXPECT_DOUBLE_EQ(specific_impact_energy(2.0, 8.0, 3.0), 0.5 * 2.0 * 9.0 / 8.0);
  // mu = 2*8/10 = 1.6, M_tot = 10.
  EXPECT_DOUBLE_EQ(reduced_specific_impact_energy(2.0, 8.0, 3.0), 0.5 * 1.6 * 9.0 / 10.0);
}

TEST(Ls12, WorkedExample100kmBasaltHeadOnMassRatio001) {
  const double m_t = sphere_mass(1e5, kBasaltRho);
  const double m_p = 0.01 * m_t;
  const double r_p = 1e5 * std::cbrt(0.01);
  // Quoted to 2 digits: 2.2e5 and 9.8e4 J/kg.
  EXPECT_NEAR(ls12_qrd_star(m_t, m_p, 1e5, r_p, 0.0, kLs12SmallBodies), 2.2e5, 0.05e5);
  EXPECT_NEAR(ls12_qrd_star(m_t, m_p, 1e5, r_p, 0.0, kLs12Strengthless), 9.8e4, 0.05e4);
  EXPECT_DOUBLE_EQ(ls12_angle_factor(m_t, m_p, 1e5, r_p, 0.0, 0.37), 1.0);
  EXPECT_DOUBLE_EQ(ls12_qrd_star(m_t, m_p, 1e5, r_p, 0.0, kLs12SmallBodies),
                   ls12_qrd_star_head_on(m_t, m_p, kLs12SmallBodies));
}

TEST(Ls12, EqualMassClosedForm) {
  // M_tot of a 1 km sphere at rho1: R_C1 = 1 km exactly; g = 1 makes the mass-ratio factor 1.
  const double m = sphere_mass(1e3, kLs12Rho1);
  const double expect = 5.0 * 0.8 * kPi * kLs12Rho1 * gravity::kG * 1e6;
  EXPECT_NEAR(ls12_qrd_star_equal_mass(m, 5.0), expect, 1e-12 * expect);
  EXPECT_NEAR(ls12_qrd_star_head_on(0.5 * m, 0.5 * m, kLs12SmallBodies), expect, 1e-12 * expect);
}

TEST(Ls12, ObliqueInteractingFraction) {
  // Head-on with l = R_t + R_p >= 2 R_p: the whole impactor interacts.
  EXPECT_DOUBLE_EQ(ls12_interacting_fraction(1.0, 0.5, 0.0), 1.0);
  // 45 degrees, R_t = 1, R_p = 0.5: l = 1.5 (1 - sin 45) = 0.43934, alpha = (3 R_p l^2 - l^3)/(4 R_p^3)
  // = 0.409456 (evaluated by hand); round-off only.
  EXPECT_NEAR(ls12_interacting_fraction(1.0, 0.5, kPi / 4), 0.4094561595137939, 1e-14);
  // Continuous where l = 2 R_p: (1 + R_p)(1 - b) = 2 R_p -> b = 1 - 2 R_p/(1 + R_p).
  const double b = 1.0 - 2.0 * 0.5 / 1.5;
  EXPECT_NEAR(ls12_interacting_fraction(1.0, 0.5, std::asin(b) + 1e-9), 1.0, 1e-7);
  // Grazing (b = 1): nothing interacts.
  EXPECT_NEAR(ls12_interacting_fraction(1.0, 0.5, kPi / 2), 0.0, 1e-15);
  // Angle factor with mubar = 0.37, masses 1 and 1/8 (same density): (mu/mu_alpha)^(2 - 1.5 mubar)
  // with mu = 1/9, mu_alpha = alpha/8/(1 + alpha/8) -> 3.294348 (evaluated by hand).
  EXPECT_NEAR(ls12_angle_factor(1.0, 0.125, 1.0, 0.5, kPi / 4, 0.37), 3.294348192228991, 1e-12);
  EXPECT_THROW(ls12_interacting_fraction(1.0, 0.5, 2.0), InvalidInput);
}

TEST(Ls12, UniversalLawAndSuperCatastrophicBranch) {
  EXPECT_DOUBLE_EQ(ls12_lr_fraction(1.0, 1.0), 0.5);
  EXPECT_DOUBLE_EQ(ls12_lr_fraction(0.0, 1.0), 1.0);
  // Continuous at Q_R = 1.8 Q*: both branches give 0.1.
  EXPECT_NEAR(ls12_lr_fraction(1.8 * (1 - 1e-12), 1.0), 0.1, 1e-11);
  EXPECT_DOUBLE_EQ(ls12_lr_fraction(1.8, 1.0), 0.1);
  EXPECT_DOUBLE_EQ(ls12_lr_fraction(3.6, 1.0), 0.1 * std::pow(2.0, -1.5));
}

void check_target_qdstar(double radius, double speed, double angle, const Ls12Params& p) {
  const double q = ls12_qdstar_target(radius, kBasaltRho, speed, angle, p.c_star, p.mubar);
  const double m_t = sphere_mass(radius, kBasaltRho);
  const double m_p = 2.0 * q * m_t / (speed * speed);
  const double r_p = radius * std::cbrt(m_p / m_t);
  const double q_r = reduced_specific_impact_energy(m_p, m_t, speed);
  const double m_lr = ls12_lr_fraction(q_r, ls12_qrd_star(m_t, m_p, radius, r_p, angle, p)) * (m_t + m_p);
  // The bisection stops at 1e-14 in ln(m_p/M_t); the law is smooth there, so 1e-9 is ample.
  EXPECT_NEAR(m_lr / m_t, 0.5, 1e-9) << "R = " << radius << " v = " << speed << " angle = " << angle;
  EXPECT_DOUBLE_EQ(specific_impact_energy(m_p, m_t, speed), q);
}

TEST(Ls12, TargetCentricQdstarReproducesHalfMass) {
  check_target_qdstar(1e5, 3e3, 0.0, kLs12SmallBodies);
  check_target_qdstar(1e5, 5e3, kPi / 4, kLs12SmallBodies);
  check_target_qdstar(1e6, 1e4, 0.0, kLs12Strengthless);
  check_target_qdstar(1e6, 1e4, kPi / 6, kLs12Strengthless);
  // Oblique impacts need more energy than head-on ones.
  EXPECT_GT(ls12_qdstar_target(1e5, kBasaltRho, 5e3, kPi / 4, 5.0, 0.37),
            ls12_qdstar_target(1e5, kBasaltRho, 5e3, 0.0, 5.0, 0.37));
  // 1 m/s cannot halve a 100 km body with an impactor up to its own mass.
  EXPECT_THROW(ls12_qdstar_target(1e5, kBasaltRho, 1.0, 0.0, 5.0, 0.37), InvalidInput);
}

}  // namespace
}  // namespace qdstar::analysis
