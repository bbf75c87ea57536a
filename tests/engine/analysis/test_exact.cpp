// Tests for engine/analysis/exact: Noh jump values and mass conservation, Sedov-Taylor xi0, energy
// and mass integrals and the shock jump, Gresho-Chan balance and continuity, the shock-tube wrapper.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>

#include "analysis/exact.hpp"
#include "core/error.hpp"

namespace qdstar::analysis {
namespace {

// Composite 5-point Gauss-Legendre on [a, b] with n panels.
double gauss(const std::function<double(double)>& f, double a, double b, int n) {
  static const double x[5] = {0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                              0.9061798459386640};
  static const double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                              0.2369268850561891, 0.2369268850561891};
  const double hp = (b - a) / n;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const double m = a + (i + 0.5) * hp;
    for (int j = 0; j < 5; ++j) sum += w[j] * f(m + 0.5 * hp * x[j]);
  }
  return 0.5 * hp * sum;
}

double omega(int d) { return d == 1 ? 2.0 : d == 2 ? 2.0 * std::numbers::pi : 4.0 * std::numbers::pi; }

// ---------------------------------------------------------------------------------------------
// Noh

TEST(Noh, JumpValuesForGamma53) {
  const double g = 5.0 / 3.0, t = 0.6;
  EXPECT_DOUBLE_EQ(noh_shock_radius(g, t), t / 3.0);
  const double rho_post[3] = {4, 16, 64};
  for (int d = 1; d <= 3; ++d) {
    SCOPED_TRACE(d);
    const FlowSample in = noh_exact(d, g, 0.1, t);  // r_s = 0.2
    EXPECT_NEAR(in.rho, rho_post[d - 1], 1e-12);
    EXPECT_EQ(in.v, 0.0);
    EXPECT_NEAR(in.p, rho_post[d - 1] / 3.0, 1e-12);
    const FlowSample out = noh_exact(d, g, 0.5, t);
    EXPECT_NEAR(out.rho, std::pow(1.0 + t / 0.5, d - 1), 1e-14);
    EXPECT_EQ(out.v, -1.0);
    EXPECT_EQ(out.p, 0.0);
  }
}

TEST(Noh, RankineHugoniotForGeneralGamma) {
  // Across the shock, in the frame moving with it at D: mass, momentum and energy fluxes match.
  for (double g : {1.2, 1.4, 5.0 / 3.0, 2.0}) {
    for (int d = 1; d <= 3; ++d) {
      SCOPED_TRACE(g);
      SCOPED_TRACE(d);
      const double t = 1.3, rs = noh_shock_radius(g, t), D = rs / t;
      const FlowSample a = noh_exact(d, g, rs * (1 + 1e-13), t);  // pre-shock, just outside
      const FlowSample b = noh_exact(d, g, rs, t);                // post-shock
      const double ua = a.v - D, ub = b.v - D;
      const double ea = a.p / ((g - 1) * a.rho), eb = b.p / ((g - 1) * b.rho);
      EXPECT_NEAR(a.rho * ua, b.rho * ub, 1e-10 * b.rho);
      EXPECT_NEAR(a.rho * ua * ua + a.p, b.rho * ub * ub + b.p, 1e-10 * b.p);
      EXPECT_NEAR(ea + a.p / a.rho + 0.5 * ua * ua, eb + b.p / b.rho + 0.5 * ub * ub, 1e-10);
      EXPECT_NEAR(eb, 0.5, 1e-12);  // all the inflow kinetic energy is thermalised
    }
  }
}

TEST(Noh, MassInABallIsInitialPlusInflow) {
  const double g = 5.0 / 3.0;
  for (int d = 1; d <= 3; ++d) {
    for (double t : {0.3, 0.6, 1.5}) {
      SCOPED_TRACE(d);
      SCOPED_TRACE(t);
      const double R = 0.8, rs = noh_shock_radius(g, t);
      auto dens = [&](double r) { return noh_exact(d, g, r, t).rho * omega(d) * std::pow(r, d - 1); };
      const double mass = gauss(dens, 0, rs, 50) + gauss(dens, rs, R, 400);
      // Initial mass rho0 omega R^d / d, plus the inflow rho(R, tau) |v| omega R^(d-1) d tau.
      auto flux = [&](double tau) {
        const FlowSample s = noh_exact(d, g, R, tau);
        return s.rho * -s.v * omega(d) * std::pow(R, d - 1);
      };
      const double tin = std::min(t, R / (0.5 * (g - 1)));  // shock still inside R
      const double expected = omega(d) * std::pow(R, d) / d + gauss(flux, 0, tin, 200);
      EXPECT_NEAR(mass, expected, 1e-10 * expected);
    }
  }
}

TEST(Noh, InitialStateAndCentre) {
  const FlowSample s = noh_exact(3, 5.0 / 3.0, 0.3, 0.0);
  EXPECT_EQ(s.rho, 1.0);
  EXPECT_EQ(s.v, -1.0);
  EXPECT_EQ(s.p, 0.0);
  EXPECT_EQ(noh_exact(2, 5.0 / 3.0, 0.0, 0.5).rho, 16.0);
  EXPECT_EQ(noh_exact(1, 5.0 / 3.0, -0.5, 0.6).v, -1.0);  // r = |x| in 1D
}

// ---------------------------------------------------------------------------------------------
// Sedov-Taylor

TEST(Sedov, Xi0) {
  EXPECT_NEAR(SedovSolution(3, 5.0 / 3.0, 1, 1).xi0(), 1.15167, 1e-4);
  // gamma = 1.4: Sedov's alpha = 0.851, xi0 = alpha^(-1/5) = 1.0328.
  EXPECT_NEAR(SedovSolution(3, 1.4, 1, 1).xi0(), 1.0328, 2e-4);
}

TEST(Sedov, ProfilesMatchSedovsTables) {
  // gamma = 1.4, normalised to the post-shock values (f/f_1, g/g_1, h/h_1) at lambda = r/R: values
  // from Sedov (1959) as tabulated by Kamm (2000, LA-UR-00-6055, tables 1-3), 4 digits.
  struct Row {
    double lambda, f, g, h;
  };
  const Row planar[] = {{0.9797, 0.9699, 0.8620, 0.9159}, {0.9013, 0.8598, 0.5159, 0.6922},
                        {0.8050, 0.7390, 0.3020, 0.5458}, {0.7029, 0.6263, 0.1823, 0.4661},
                        {0.5925, 0.5173, 0.1075, 0.4230}, {0.4161, 0.3580, 0.0415, 0.3964},
                        {0.2320, 0.1989, 0.0095, 0.3905}, {0.1040, 0.0891, 0.0013, 0.3900}};
  const Row cylindrical[] = {{0.9802, 0.9645, 0.7651, 0.8658}, {0.9476, 0.9097, 0.5161, 0.7122},
                             {0.9096, 0.8514, 0.3450, 0.5982}, {0.8442, 0.7638, 0.1892, 0.4884},
                             {0.7242, 0.6327, 0.0718, 0.4074}, {0.5745, 0.4943, 0.0208, 0.3794},
                             {0.3654, 0.3133, 0.0021, 0.3732}, {0.1000, 0.0857, 0.0000, 0.3729}};
  const Row spherical[] = {{0.9913, 0.9814, 0.8388, 0.9116}, {0.9773, 0.9529, 0.6454, 0.7992},
                           {0.9342, 0.8745, 0.3248, 0.5929}, {0.8747, 0.7872, 0.1508, 0.4674},
                           {0.7950, 0.6952, 0.0620, 0.4021}, {0.6788, 0.5844, 0.0174, 0.3732},
                           {0.4560, 0.3909, 0.0009, 0.3656}, {0.2000, 0.1714, 0.0000, 0.3655}};
  const Row* tables[] = {planar, cylindrical, spherical};
  const double g = 1.4, f1 = 2 / (g + 1), g1 = (g + 1) / (g - 1), h1 = 2 / (g + 1);
  for (int d = 1; d <= 3; ++d) {
    const SedovSolution s(d, g, 1, 1);
    for (int i = 0; i < 8; ++i) {
      const Row& r = tables[d - 1][i];
      SCOPED_TRACE(d);
      SCOPED_TRACE(r.lambda);
      const auto q = s.profile(r.lambda);
      EXPECT_NEAR(q.f / f1, r.f, 1e-4);
      EXPECT_NEAR(q.g / g1, r.g, 1e-4);
      EXPECT_NEAR(q.h / h1, r.h, 1e-4);
    }
  }
  // Kamm & Timmes (2007): alpha = E/(rho R^5/t^2) = 0.851072 for the spherical gamma = 1.4 case.
  EXPECT_NEAR(std::pow(SedovSolution(3, 1.4, 1, 1).xi0(), -5.0), 0.851072, 1e-6);
}

TEST(Sedov, ShockRadiusScaling) {
  const SedovSolution s(3, 5.0 / 3.0, 2.5, 0.7);
  const double t = 0.3;
  EXPECT_NEAR(s.shock_radius(t), s.xi0() * std::pow(2.5 * t * t / 0.7, 0.2), 1e-14);
  EXPECT_NEAR(s.shock_speed(t), 0.4 * s.shock_radius(t) / t, 1e-14);
  const double dt = 1e-6;
  EXPECT_NEAR(s.shock_speed(t), (s.shock_radius(t + dt) - s.shock_radius(t - dt)) / (2 * dt), 1e-8);
}

TEST(Sedov, JumpJustBehindTheShock) {
  for (double g : {1.4, 5.0 / 3.0}) {
    SCOPED_TRACE(g);
    const double rho = 0.7;
    const SedovSolution s(3, g, 2.5, rho);
    const double t = 0.3, R = s.shock_radius(t), U = s.shock_speed(t);
    const FlowSample b = s.at(R * (1 - 1e-9), t);
    EXPECT_NEAR(b.rho / rho, (g + 1) / (g - 1), 1e-6);
    EXPECT_NEAR(b.v, 2 * U / (g + 1), 1e-6 * U);
    EXPECT_NEAR(b.p, 2 * rho * U * U / (g + 1), 1e-6 * rho * U * U);
    const FlowSample a = s.at(R * (1 + 1e-9), t);
    EXPECT_EQ(a.rho, rho);
    EXPECT_EQ(a.v, 0.0);
    EXPECT_EQ(a.p, 0.0);
  }
}

// Energy and mass inside the shock from the sampled profile, in d dimensions.
void check_integrals(int d, double g, double E, double rho, double t, double tol) {
  const SedovSolution s(d, g, E, rho);
  const double R = s.shock_radius(t);
  auto energy = [&](double r) {
    const FlowSample q = s.at(r, t);
    return (0.5 * q.rho * q.v * q.v + q.p / (g - 1)) * omega(d) * std::pow(r, d - 1);
  };
  auto mass = [&](double r) { return s.at(r, t).rho * omega(d) * std::pow(r, d - 1); };
  EXPECT_NEAR(gauss(energy, 0, R, 2000), E, tol * E);
  // The blast has swept up all the gas inside R.
  const double m0 = rho * omega(d) * std::pow(R, d) / d;
  EXPECT_NEAR(gauss(mass, 0, R, 2000), m0, tol * m0);
}

TEST(Sedov, EnergyAndMassIntegrals3D) {
  check_integrals(3, 5.0 / 3.0, 1.0, 1.0, 1.0, 1e-3);
  check_integrals(3, 5.0 / 3.0, 2.5, 0.7, 0.3, 1e-3);
  check_integrals(3, 1.4, 1.0, 1.0, 0.05, 1e-3);
}

TEST(Sedov, EnergyAndMassIntegrals1Dand2D) {
  check_integrals(1, 1.4, 1.0, 1.0, 0.5, 1e-3);
  check_integrals(2, 1.4, 1.0, 1.0, 0.5, 1e-3);
  check_integrals(2, 5.0 / 3.0, 3.0, 2.0, 0.2, 1e-3);
}

TEST(Sedov, CentreIsHotAndEmpty) {
  const SedovSolution s(3, 5.0 / 3.0, 1, 1);
  const auto c = s.profile(1e-8);
  const auto c0 = s.profile(0.0);
  EXPECT_LT(c.g, 1e-10);
  EXPECT_GT(c.h, 0.0);
  EXPECT_NEAR(c0.h, c.h, 1e-6 * c.h);  // pressure tends to a constant
  // f -> lambda / gamma near the centre (homologous expansion of the hot core).
  EXPECT_NEAR(s.profile(1e-3).f / 1e-3, 3.0 / 5.0, 1e-3);
}

TEST(Sedov, RejectsBadInput) {
  EXPECT_THROW(SedovSolution(4, 1.4, 1, 1), InvalidInput);
  EXPECT_THROW(SedovSolution(3, 1.0, 1, 1), InvalidInput);
  EXPECT_THROW(SedovSolution(3, 1.4, 0, 1), InvalidInput);
  EXPECT_THROW(SedovSolution(3, 1.4, 1, -1), InvalidInput);
}

// ---------------------------------------------------------------------------------------------
// Gresho-Chan

TEST(Gresho, PressureBalancesCentrifugal) {
  const double h = 1e-5;
  for (double r : {0.02, 0.05, 0.1, 0.15, 0.19, 0.21, 0.25, 0.3, 0.35, 0.39, 0.45, 0.8}) {
    SCOPED_TRACE(r);
    const double dpdr = (gresho_pressure(r + h) - gresho_pressure(r - h)) / (2 * h);
    const double v = gresho_v_phi(r);
    EXPECT_NEAR(dpdr, v * v / r, 1e-6);
  }
}

TEST(Gresho, Continuity) {
  for (double r : {0.2, 0.4}) {
    SCOPED_TRACE(r);
    const double e = 1e-12;
    EXPECT_NEAR(gresho_pressure(r - e), gresho_pressure(r + e), 1e-10);
    EXPECT_NEAR(gresho_v_phi(r - e), gresho_v_phi(r + e), 1e-10);
  }
  EXPECT_DOUBLE_EQ(gresho_pressure(0.0), 5.0);
  EXPECT_DOUBLE_EQ(gresho_pressure(0.2), 5.5);
  EXPECT_DOUBLE_EQ(gresho_pressure(1.0), 3.0 + 4.0 * std::log(2.0));
  EXPECT_DOUBLE_EQ(gresho_v_phi(0.2), 1.0);
}

TEST(Gresho, CartesianVelocityIsCounterClockwise) {
  const Vec2 v = gresho_velocity(0.1, 0.0);
  EXPECT_NEAR(v.x, 0.0, 1e-15);
  EXPECT_NEAR(v.y, 0.5, 1e-15);
  const Vec2 w = gresho_velocity(0.0, 0.3);
  EXPECT_NEAR(w.x, -0.5, 1e-15);
  EXPECT_NEAR(w.y, 0.0, 1e-15);
  const Vec2 o = gresho_velocity(0.0, 0.0);
  EXPECT_EQ(o.x, 0.0);
  EXPECT_EQ(o.y, 0.0);
}

// ---------------------------------------------------------------------------------------------
// Shock tube

TEST(ShockTube, SodThroughTheWrapper) {
  const riemann::State L{1, 0, 1, std::sqrt(1.4)}, R{0.125, 0, 0.1, std::sqrt(1.4 * 0.8)};
  EXPECT_NEAR(shock_tube_exact(L, R, 1.4, 0.5, 0.55, 0.25).rho, 0.42632, 0.5e-5);
  EXPECT_NEAR(shock_tube_exact(L, R, 1.4, 0.5, 0.8, 0.25).rho, 0.26557, 0.5e-5);
  EXPECT_EQ(shock_tube_exact(L, R, 1.4, 0.5, 0.4, 0.0).rho, 1.0);
  EXPECT_EQ(shock_tube_exact(L, R, 1.4, 0.5, 0.6, 0.0).rho, 0.125);
}

}  // namespace
}  // namespace qdstar::analysis
