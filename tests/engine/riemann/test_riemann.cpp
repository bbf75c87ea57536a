// Tests for engine/riemann: Toro's five problems (Toro 2009, tables 4.2-4.3; docs/physics.md section 7,
// Riemann solvers), mirror symmetry, van Leer accuracy, the acoustic solver's linear formula, and the sampled exact
// solution (regions, fan, wave positions, conservation including vacuum).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <vector>

#include "riemann/riemann.hpp"

namespace qdstar::riemann {
namespace {

constexpr double kGamma = 1.4;

State ideal(double rho, double u, double p, double gamma = kGamma) {
  return State{rho, u, p, std::sqrt(gamma * p / rho)};
}

struct ToroCase {
  const char* name;
  State L, R;
  double p_star, u_star;  // Toro's values to the digits he gives
  double p_tol, u_tol;    // half a unit in the last digit
};

std::array<ToroCase, 5> toro_cases() {
  return {{
      {"1 Sod", ideal(1, 0, 1), ideal(0.125, 0, 0.1), 0.30313, 0.92745, 0.5e-5, 0.5e-5},
      {"2 123", ideal(1, -2, 0.4), ideal(1, 2, 0.4), 0.00189, 0.0, 0.5e-5, 1e-12},
      {"3", ideal(1, 0, 1000), ideal(1, 0, 0.01), 460.894, 19.5975, 0.5e-3, 0.5e-4},
      {"4", ideal(1, 0, 0.01), ideal(1, 0, 100), 46.0950, -6.19633, 0.5e-4, 0.5e-5},
      // Test 5's data are tests 3 and 4's star states rounded to 6 digits; that rounding alone moves
      // p* by ~Z du ~ 150 * 5e-5 = 0.0075, so Toro's last digit cannot be reproduced: 1e-5 relative.
      {"5", ideal(5.99924, 19.5975, 460.894), ideal(5.99242, -6.19633, 46.0950), 1691.64, 8.68975,
       1691.64e-5, 8.69e-5},
  }};
}

State mirror(const State& s) { return State{s.rho, -s.u, s.p, s.c}; }

// Independent pressure function (Toro eqs. 4.6-4.7), for residual checks.
double f_toro(double p, const State& k, double g) {
  const double c = std::sqrt(g * k.p / k.rho);
  if (p > k.p) {
    const double A = 2.0 / ((g + 1.0) * k.rho), B = (g - 1.0) / (g + 1.0) * k.p;
    return (p - k.p) * std::sqrt(A / (p + B));
  }
  return 2.0 * c / (g - 1.0) * (std::pow(p / k.p, (g - 1.0) / (2.0 * g)) - 1.0);
}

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

// ---------------------------------------------------------------------------------------------
// exact_ideal

TEST(ExactIdeal, ToroStarStates) {
  for (const auto& tc : toro_cases()) {
    SCOPED_TRACE(tc.name);
    const Star s = exact_ideal(tc.L, tc.R, kGamma);
    EXPECT_NEAR(s.p, tc.p_star, tc.p_tol);
    EXPECT_NEAR(s.u, tc.u_star, tc.u_tol);
    EXPECT_TRUE(s.converged);
    EXPECT_GE(s.iterations, 1);
    EXPECT_LE(s.iterations, 20);
  }
}

TEST(ExactIdeal, ResidualOfThePressureEquation) {
  for (const auto& tc : toro_cases()) {
    SCOPED_TRACE(tc.name);
    const Star s = exact_ideal(tc.L, tc.R, kGamma, 1e-12);
    const double fl = f_toro(s.p, tc.L, kGamma), fr = f_toro(s.p, tc.R, kGamma);
    const double scale = tc.L.c + tc.R.c + std::abs(tc.R.u - tc.L.u);
    EXPECT_LE(std::abs(fl + fr + tc.R.u - tc.L.u), 1e-10 * scale);
    EXPECT_NEAR(s.u, 0.5 * (tc.L.u + tc.R.u) + 0.5 * (fr - fl), 1e-10 * scale);
  }
}

TEST(ExactIdeal, MirrorSymmetry) {
  for (const auto& tc : toro_cases()) {
    SCOPED_TRACE(tc.name);
    const Star a = exact_ideal(tc.L, tc.R, kGamma);
    const Star b = exact_ideal(mirror(tc.R), mirror(tc.L), kGamma);
    EXPECT_NEAR(b.p, a.p, 1e-12 * a.p);
    EXPECT_NEAR(b.u, -a.u, 1e-12 * (std::abs(a.u) + tc.L.c + tc.R.c));
    EXPECT_EQ(a.iterations, b.iterations);
  }
}

TEST(ExactIdeal, TheStartAloneIsExactForTwoRarefactions) {
  // TRRS is the exact solution when both waves are rarefactions: Newton stops at once.
  const auto tc = toro_cases()[1];
  const Star s = exact_ideal(tc.L, tc.R, kGamma);
  EXPECT_LE(s.iterations, 2);
}

TEST(ExactIdeal, ToleranceIsHonoured) {
  const auto tc = toro_cases()[2];
  const Star tight = exact_ideal(tc.L, tc.R, kGamma, 1e-14);
  const Star loose = exact_ideal(tc.L, tc.R, kGamma, 1e-4);
  EXPECT_NEAR(loose.p, tight.p, 1e-4 * tight.p);
  EXPECT_LE(loose.iterations, tight.iterations);
}

TEST(ExactIdeal, MaxIterZeroReturnsTheStart) {
  const auto tc = toro_cases()[0];
  const Star s = exact_ideal(tc.L, tc.R, kGamma, 1e-10, 0);
  EXPECT_EQ(s.iterations, 0);
  EXPECT_FALSE(s.converged);
  EXPECT_GT(s.p, 0.0);
  EXPECT_TRUE(std::isfinite(s.u));
}

TEST(ExactIdeal, VacuumGeneration) {
  // 2 (cL + cR)/(g-1) = 7.48 < du = 8.
  const State L = ideal(1, -4, 0.4), R = ideal(1, 4, 0.4);
  const Star s = exact_ideal(L, R, kGamma);
  EXPECT_EQ(s.p, 0.0);
  EXPECT_NEAR(s.u, 0.0, 1e-15);
  // Asymmetric: u* is the mean of the two vacuum fronts u_L + 2 c_L/(g-1), u_R - 2 c_R/(g-1).
  const State L2 = ideal(1, -5, 1.0), R2 = ideal(0.5, 6, 0.2);
  const Star s2 = exact_ideal(L2, R2, kGamma);
  EXPECT_EQ(s2.p, 0.0);
  EXPECT_NEAR(s2.u, 0.5 * ((L2.u + 5 * L2.c) + (R2.u - 5 * R2.c)), 1e-14);
  // Just short of vacuum (du = 0.999 of the threshold): 2 (2c/(g-1)) ((p/p_K)^z - 1) = -du gives
  // (p*/p_K)^z = 0.001, p* = 0.4e-21, 21 decades below the data.
  const double c = std::sqrt(1.4 * 0.4);
  const State L3 = ideal(1, -5 * c * 0.999, 0.4), R3 = ideal(1, 5 * c * 0.999, 0.4);
  const Star s3 = exact_ideal(L3, R3, kGamma);
  EXPECT_NEAR(s3.p, 0.4 * std::pow(0.001, 7.0), 1e-6 * 0.4e-21);
  EXPECT_TRUE(s3.converged);
  EXPECT_LE(s3.iterations, 20);
}

TEST(ExactIdeal, VacuumStates) {
  const State L = ideal(1, 0.5, 1), V{0, 0, 0, 0};
  const Star a = exact_ideal(L, V, kGamma);
  EXPECT_EQ(a.p, 0.0);
  EXPECT_NEAR(a.u, 0.5 + 5 * L.c, 1e-14);
  const Star b = exact_ideal(V, mirror(L), kGamma);
  EXPECT_EQ(b.p, 0.0);
  EXPECT_NEAR(b.u, -a.u, 1e-14);
}

TEST(ExactIdeal, ColdGasesCollide) {
  // p = 0 on both sides: two strong shocks, sqrt(A_L p) + sqrt(A_R p) = u_L - u_R.
  const State L{1, 1, 0, 0}, R{2, -1, 0, 0};
  const Star s = exact_ideal(L, R, kGamma);
  const double AL = 2.0 / (2.4 * 1), AR = 2.0 / (2.4 * 2);
  EXPECT_NEAR(std::sqrt(AL * s.p) + std::sqrt(AR * s.p), 2.0, 1e-14);
  EXPECT_NEAR(s.u, 1 - std::sqrt(AL * s.p), 1e-14);
  // One cold side, one hot.
  const State H = ideal(1, 0, 1);
  const Star t = exact_ideal(H, State{1, -1, 0, 0}, kGamma);
  EXPECT_TRUE(t.converged);
  EXPECT_NEAR(f_toro(t.p, H, kGamma) + t.p * std::sqrt(2.0 / 2.4 / t.p) - 1.0, 0.0, 1e-10);
}

TEST(ExactIdeal, NegativePressureIsTreatedAsCold) {
  const Star a = exact_ideal(State{1, 1, -5, 0}, State{1, -1, -3, 0}, kGamma);
  const Star b = exact_ideal(State{1, 1, 0, 0}, State{1, -1, 0, 0}, kGamma);
  EXPECT_EQ(a.p, b.p);
  EXPECT_EQ(a.u, b.u);
}

TEST(ExactIdeal, RandomStatesConvergeFast) {
  // Deterministic sweep over 12 decades of pressure ratio, density ratios of 1e6 and Mach numbers
  // up to ~10 either way; checks the residual of the pressure equation and the iteration count.
  std::uint64_t x = 88172645463325252ULL;
  auto uniform = [&x]() {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return static_cast<double>(x >> 11) * 0x1.0p-53;
  };
  int worst = 0;
  for (int i = 0; i < 20000; ++i) {
    const double g = 1.1 + 2.0 * uniform();
    const State L = ideal(std::pow(10.0, 6 * uniform() - 3), 0, std::pow(10.0, 12 * uniform() - 6), g);
    State R = ideal(std::pow(10.0, 6 * uniform() - 3), 0, std::pow(10.0, 12 * uniform() - 6), g);
    R.u = (20 * uniform() - 10) * std::max(L.c, R.c);
    const Star s = exact_ideal(L, R, g);
    const double du = R.u - L.u;
    if (2.0 / (g - 1.0) * (L.c + R.c) <= du) {
      EXPECT_EQ(s.p, 0.0);
      continue;
    }
    ASSERT_TRUE(s.converged) << i;
    ASSERT_GT(s.p, 0.0) << i;
    const double res = f_toro(s.p, L, g) + f_toro(s.p, R, g) + du;
    ASSERT_LE(std::abs(res), 1e-8 * (L.c + R.c + std::abs(du))) << i;
    worst = std::max(worst, s.iterations);
  }
  EXPECT_LE(worst, 20);
  std::printf("exact_ideal: worst iteration count over the sweep %d\n", worst);
}

// ---------------------------------------------------------------------------------------------
// van Leer

TEST(VanLeer, WithinHalfAPercentOfExact) {
  const auto cases = toro_cases();
  for (int i : {0, 2, 3, 4}) {
    SCOPED_TRACE(cases[i].name);
    const Star e = exact_ideal(cases[i].L, cases[i].R, kGamma);
    const Star v = van_leer(cases[i].L, cases[i].R, kGamma);
    EXPECT_NEAR(v.p, e.p, 5e-3 * e.p);
    EXPECT_NEAR(v.u, e.u, 5e-3 * (std::abs(e.u) + cases[i].L.c + cases[i].R.c));
    EXPECT_EQ(v.iterations, 5);
  }
}

TEST(VanLeer, NonNegativeOnTheNearVacuumProblem) {
  const auto tc = toro_cases()[1];
  const Star v = van_leer(tc.L, tc.R, kGamma);
  EXPECT_GE(v.p, 0.0);
  EXPECT_LT(v.p, 0.4);
  EXPECT_NEAR(v.u, 0.0, 1e-12);
  const Star f = van_leer(tc.L, tc.R, kGamma, 5, 0.01);
  EXPECT_GE(f.p, 0.01);
}

TEST(VanLeer, ConvergesToExactWithMoreIterations) {
  // With the rarefaction form of W and Z the iteration is Newton's method on u*_R(p) = u*_L(p).
  for (const auto& tc : toro_cases()) {
    SCOPED_TRACE(tc.name);
    const Star e = exact_ideal(tc.L, tc.R, kGamma, 1e-14);
    const Star v = van_leer(tc.L, tc.R, kGamma, 100);
    EXPECT_NEAR(v.p, e.p, 1e-9 * e.p);
    EXPECT_NEAR(v.u, e.u, 1e-9 * (std::abs(e.u) + tc.L.c + tc.R.c));
  }
}

TEST(VanLeer, MirrorSymmetry) {
  for (const auto& tc : toro_cases()) {
    SCOPED_TRACE(tc.name);
    const Star a = van_leer(tc.L, tc.R, kGamma);
    const Star b = van_leer(mirror(tc.R), mirror(tc.L), kGamma);
    EXPECT_NEAR(b.p, a.p, 1e-12 * a.p);
    EXPECT_NEAR(b.u, -a.u, 1e-12 * (std::abs(a.u) + tc.L.c + tc.R.c));
  }
}

// ---------------------------------------------------------------------------------------------
// acoustic

TEST(Acoustic, IsExactlyTheLinearFormula) {
  const State L{2.0, 0.3, 5.0, 1.7}, R{1.5, -0.2, 4.0, 2.1};
  const Star s = acoustic(L, R);
  const double ZL = 2.0 * 1.7, ZR = 1.5 * 2.1;
  EXPECT_DOUBLE_EQ(s.u, (ZL * 0.3 + ZR * -0.2 + 5.0 - 4.0) / (ZL + ZR));
  EXPECT_DOUBLE_EQ(s.p, (ZR * 5.0 + ZL * 4.0 + ZL * ZR * (0.3 - -0.2)) / (ZL + ZR));
  // p* is the same from either side's acoustic wave: p* = p_L - Z_L (u* - u_L) = p_R + Z_R (u* - u_R).
  EXPECT_NEAR(s.p, L.p - ZL * (s.u - L.u), 1e-13);
  EXPECT_NEAR(s.p, R.p + ZR * (s.u - R.u), 1e-13);
  EXPECT_EQ(s.iterations, 0);
}

TEST(Acoustic, WorksInTension) {
  // Tillotson-like tension: p < 0 on both sides; the formula needs only rho, p, c.
  const State L{2700, 10, -2e9, 3000}, R{2650, -10, -1e9, 2900};
  const Star s = acoustic(L, R);
  EXPECT_TRUE(std::isfinite(s.p));
  EXPECT_NEAR(s.p, L.p - L.rho * L.c * (s.u - L.u), 1e-6 * std::abs(s.p));
  EXPECT_NEAR(s.p, R.p + R.rho * R.c * (s.u - R.u), 1e-6 * std::abs(s.p));
  EXPECT_LT(s.p, 0.0);
}

TEST(Acoustic, AgreesWithExactForSmallJumps) {
  // 1% jumps in every variable: the linear solver is second-order accurate in the jump.
  const State L = ideal(1.0, 0.0, 1.0);
  const State R = ideal(0.99, 0.01 * L.c, 0.99);
  const State R2 = ideal(1.01, -0.01 * L.c, 1.01);
  for (const State& r : {R, R2}) {
    const Star a = acoustic(L, r);
    const Star e = exact_ideal(L, r, kGamma, 1e-14);
    EXPECT_NEAR(a.p, e.p, 1e-4 * e.p);
    EXPECT_NEAR(a.u, e.u, 1e-4 * L.c);
  }
  // and the error is second order: 10x smaller jump, ~100x smaller error.
  const State Rs = ideal(0.999, 0.001 * L.c, 0.999);
  const double err1 = std::abs(acoustic(L, R).p - exact_ideal(L, R, kGamma, 1e-14).p);
  const double err2 = std::abs(acoustic(L, Rs).p - exact_ideal(L, Rs, kGamma, 1e-14).p);
  EXPECT_LT(err2, err1 / 50);
}

// ---------------------------------------------------------------------------------------------
// ExactSolution sampling, Sod at t = 0.25 (interface at x = 0.5).

class SodProfile : public ::testing::Test {
 protected:
  static constexpr double t = 0.25, x0 = 0.5;
  const State L = ideal(1, 0, 1), R = ideal(0.125, 0, 0.1);
  const ExactSolution sol{L, R, kGamma};
  Sample at(double x) const { return sol.at((x - x0) / t); }
};

TEST_F(SodProfile, StarValues) {
  EXPECT_NEAR(sol.p_star(), 0.30313, 0.5e-5);
  EXPECT_NEAR(sol.u_star(), 0.92745, 0.5e-5);
  EXPECT_FALSE(sol.vacuum());
}

TEST_F(SodProfile, LeftState) {
  const Sample s = at(0.1);  // head of the fan at 0.5 - 1.183 * 0.25 = 0.204
  EXPECT_EQ(s.rho, 1.0);
  EXPECT_EQ(s.u, 0.0);
  EXPECT_EQ(s.p, 1.0);
}

TEST_F(SodProfile, InsideTheFan) {
  // Independently: in a left-facing centred fan, xi = u - c and the Riemann invariant
  // u + 2c/(g-1) = 2 c_L/(g-1); then rho = (c/c_L)^(2/(g-1)) and p = rho^g (isentropic).
  for (double x : {0.25, 0.3, 0.4, 0.45}) {
    SCOPED_TRACE(x);
    const double xi = (x - x0) / t;
    const double k = 2.0 / (kGamma - 1.0);
    const double c = (k * L.c - xi) / (1.0 + k);
    const double u = xi + c;
    const double rho = std::pow(c / L.c, k);
    const Sample s = at(x);
    EXPECT_NEAR(s.u, u, 1e-13);
    EXPECT_NEAR(s.rho, rho, 1e-13);
    EXPECT_NEAR(s.p, std::pow(rho, kGamma), 1e-13);
  }
}

TEST_F(SodProfile, StarRegions) {
  const Sample sl = at(0.55);  // between the fan tail (0.48) and the contact (0.73)
  EXPECT_NEAR(sl.rho, 0.42632, 0.5e-5);
  EXPECT_NEAR(sl.u, 0.92745, 0.5e-5);
  EXPECT_NEAR(sl.p, 0.30313, 0.5e-5);
  const Sample sr = at(0.8);  // between the contact and the shock (0.938)
  EXPECT_NEAR(sr.rho, 0.26557, 0.5e-5);
  EXPECT_NEAR(sr.u, 0.92745, 0.5e-5);
  EXPECT_NEAR(sr.p, 0.30313, 0.5e-5);
}

TEST_F(SodProfile, ShockPosition) {
  const double xs = x0 + 1.75216 * t;  // 0.5 + shock speed * t, to +-1.25e-6
  const Sample before = at(xs - 1e-5), after = at(xs + 1e-5);
  EXPECT_NEAR(before.rho, 0.26557, 0.5e-5);
  EXPECT_EQ(after.rho, 0.125);
  EXPECT_EQ(after.u, 0.0);
  EXPECT_EQ(after.p, 0.1);
  const Sample far = at(0.95);
  EXPECT_EQ(far.rho, 0.125);
}

TEST_F(SodProfile, ContactPosition) {
  const double xc = x0 + 0.92745 * t;
  EXPECT_NEAR(at(xc - 1e-5).rho, 0.42632, 0.5e-5);
  EXPECT_NEAR(at(xc + 1e-5).rho, 0.26557, 0.5e-5);
}

// Totals of mass, momentum and energy over [a, b] at time t, integrating the sampled solution piece
// by piece between the given breakpoints (the wave positions).
std::array<double, 3> totals(const ExactSolution& sol, double gamma, double x0, double t, double a,
                             double b, std::vector<double> cuts) {
  cuts.push_back(a);
  cuts.push_back(b);
  std::sort(cuts.begin(), cuts.end());
  std::array<double, 3> tot{0, 0, 0};
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    const double lo = std::clamp(cuts[i], a, b), hi = std::clamp(cuts[i + 1], a, b);
    if (hi <= lo) continue;
    auto q = [&](int k) {
      return [&, k](double x) {
        const Sample s = sol.at((x - x0) / t);
        if (k == 0) return s.rho;
        if (k == 1) return s.rho * s.u;
        return s.p / (gamma - 1.0) + 0.5 * s.rho * s.u * s.u;
      };
    };
    for (int k = 0; k < 3; ++k) tot[k] += gauss(q(k), lo, hi, 200);
  }
  return tot;
}

TEST_F(SodProfile, ConservationOverTheTube) {
  // Waves stay inside [0, 1] up to t = 0.25, so the mass and energy fluxes through the ends vanish
  // (u = 0 there) and their totals are the initial ones: mass 0.5 + 0.0625, energy
  // (0.5 + 0.05)/(g-1). The momentum flux rho u^2 + p does not: d/dt int rho u = p_L - p_R.
  const double z = (kGamma - 1.0) / (2.0 * kGamma);
  const double head = -L.c, tail = sol.u_star() - L.c * std::pow(sol.p_star() / L.p, z);
  const double shock =
      R.u + R.c * std::sqrt((kGamma + 1.0) / (2.0 * kGamma) * sol.p_star() / R.p + z);
  std::vector<double> cuts;
  for (double xi : {head, tail, sol.u_star(), shock}) cuts.push_back(x0 + xi * t);
  const auto tot = totals(sol, kGamma, x0, t, 0.0, 1.0, cuts);
  EXPECT_NEAR(tot[0], 0.5625, 1e-6);
  EXPECT_NEAR(tot[1], t * (L.p - R.p), 1e-6);
  EXPECT_NEAR(tot[2], 0.55 / (kGamma - 1.0), 1e-6);
  EXPECT_NEAR(shock, 1.75216, 0.5e-5);
}

TEST(ExactSolutionVacuum, GeneratedVacuumConservesWithBoundaryFluxes) {
  // Two strong rarefactions open a vacuum around x0. The left and right states leave through the
  // ends of [0, 1]: d/dt int q = F(q_L) - F(q_R) with F = (rho u, rho u^2 + p, u (E + p)).
  const State L = ideal(1, -4, 0.4), R = ideal(1, 4, 0.4);
  const ExactSolution sol(L, R, kGamma);
  ASSERT_TRUE(sol.vacuum());
  const double t = 0.05, x0 = 0.5, k = 2.0 / (kGamma - 1.0);
  EXPECT_EQ(sol.at(0.0).rho, 0.0);
  EXPECT_EQ(sol.at(0.0).p, 0.0);
  std::vector<double> cuts;
  for (double xi : {L.u - L.c, L.u + k * L.c, R.u - k * R.c, R.u + R.c}) cuts.push_back(x0 + xi * t);
  const auto tot = totals(sol, kGamma, x0, t, 0.0, 1.0, cuts);
  auto E = [](const State& s) { return s.p / (kGamma - 1.0) + 0.5 * s.rho * s.u * s.u; };
  const double m0 = 0.5 * (L.rho + R.rho), mom0 = 0.5 * (L.rho * L.u + R.rho * R.u), e0 = 0.5 * (E(L) + E(R));
  const double dm = t * (L.rho * L.u - R.rho * R.u);
  const double dmom = t * ((L.rho * L.u * L.u + L.p) - (R.rho * R.u * R.u + R.p));
  const double de = t * (L.u * (E(L) + L.p) - R.u * (E(R) + R.p));
  EXPECT_NEAR(tot[0], m0 + dm, 1e-6);
  EXPECT_NEAR(tot[1], mom0 + dmom, 1e-6);
  EXPECT_NEAR(tot[2], e0 + de, 1e-6);
}

TEST(ExactSolutionVacuum, ExpansionIntoAVacuumState) {
  const State L = ideal(1, 0, 1), V{0, 0, 0, 0};
  const ExactSolution sol(L, V, kGamma);
  ASSERT_TRUE(sol.vacuum());
  const double k = 2.0 / (kGamma - 1.0), front = k * L.c;
  EXPECT_EQ(sol.p_star(), 0.0);
  EXPECT_NEAR(sol.u_star(), front, 1e-14);
  EXPECT_EQ(sol.at(-2.0).rho, 1.0);
  EXPECT_EQ(sol.at(front * 1.0001).rho, 0.0);
  EXPECT_GT(sol.at(front * 0.9).rho, 0.0);
  // In [0, 1] with x0 = 0.5 and t = 0.05 mass and energy stay (nothing reaches the ends); the
  // pressure at x = 0 pushes momentum in: p_L t.
  const auto tot = totals(sol, kGamma, 0.5, 0.05, 0.0, 1.0, {0.5 - 0.05 * L.c, 0.5 + 0.05 * front});
  EXPECT_NEAR(tot[0], 0.5, 1e-6);
  EXPECT_NEAR(tot[1], 0.05 * L.p, 1e-6);
  EXPECT_NEAR(tot[2], 0.5 / (kGamma - 1.0), 1e-6);
  // The mirror: vacuum on the left.
  const ExactSolution m(V, mirror(L), kGamma);
  EXPECT_NEAR(m.u_star(), -front, 1e-14);
  EXPECT_NEAR(m.at(-0.3).rho, sol.at(0.3).rho, 1e-14);
  EXPECT_NEAR(m.at(-0.3).u, -sol.at(0.3).u, 1e-14);
}

TEST(ExactSolutionMirror, ProfilesMirror) {
  for (const auto& tc : toro_cases()) {
    SCOPED_TRACE(tc.name);
    const ExactSolution a(tc.L, tc.R, kGamma), b(mirror(tc.R), mirror(tc.L), kGamma);
    for (double xi = -30; xi <= 30; xi += 0.37) {
      const Sample sa = a.at(xi), sb = b.at(-xi);
      EXPECT_NEAR(sb.rho, sa.rho, 1e-9 * (1 + sa.rho));
      EXPECT_NEAR(sb.p, sa.p, 1e-9 * (1 + sa.p));
      EXPECT_NEAR(sb.u, -sa.u, 1e-9 * (1 + std::abs(sa.u)));
    }
  }
}

}  // namespace
}  // namespace qdstar::riemann
