// Self-gravity: the softened pair law (continuity, force = -grad phi, Newtonian beyond 3h), and the
// tree against the direct-sum oracle on uniform, centrally concentrated and two-body distributions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "gravity/gravity.hpp"
#include "gravity/softening.hpp"

namespace qg = qdstar::gravity;

TEST(Softening, NewtonianBeyondSupportAndContinuous) {
  // The kernel holds all its mass inside q = 3: both factors meet the Newtonian ones there.
  EXPECT_NEAR(qg::force_factor(3.0 - 1e-12), 1.0 / 27.0, 1e-10);
  EXPECT_NEAR(qg::potential_factor(3.0 - 1e-12), 1.0 / 3.0, 1e-10);
  // The series (q < 0.1) and the closed form agree where they meet.
  EXPECT_NEAR(qg::cancel_factor(0.1 - 1e-9), qg::cancel_factor(0.1 + 1e-9), 1e-9);
  // Finite at the centre: g(0) = 4/(sqrt(pi) I) (1/3 - e^-9/3).
  EXPECT_TRUE(std::isfinite(qg::force_factor(0.0)));
  EXPECT_TRUE(std::isfinite(qg::potential_factor(0.0)));
}

TEST(Softening, ForceIsMinusGradientOfPotential) {
  // a = -dphi/dr: g(q) q = -dp/dq, checked by central differences.
  for (double q : {0.05, 0.3, 0.9, 1.5, 2.2, 2.9, 3.5}) {
    const double e = 1e-5;
    const double dp = (qg::potential_factor(q + e) - qg::potential_factor(q - e)) / (2 * e);
    EXPECT_NEAR(qg::force_factor(q) * q, -dp, 1e-8) << "q = " << q;
  }
}

TEST(Softening, TableMatchesClosedForm) {
  const auto& tab = qg::SofteningTable::get();
  for (double q = 0; q < 3; q += 0.00731) {
    double g, p;
    tab.factors(q, g, p);
    EXPECT_NEAR(g, qg::force_factor(q), 1e-7 * qg::force_factor(q)) << q;
    EXPECT_NEAR(p, qg::potential_factor(q), 1e-7 * qg::potential_factor(q)) << q;
  }
}

TEST(Softening, SeriesMatchesClosedForm) {
  // The polynomials of the particle loops: relative error below 1e-8 on [0, 3], and at q = 3 the
  // Newtonian values (the loops reach the Newtonian range through q = 3).
  const auto& ser = qg::SofteningSeries::get();
  for (int i = 0; i <= 3000; ++i) {
    const double q = 3.0 * i / 3000 * (1 - 1e-15);
    double g, p;
    ser.factors_q2(q * q, g, p);
    EXPECT_NEAR(g, qg::force_factor(q), 1e-8 * qg::force_factor(q)) << q;
    EXPECT_NEAR(p, qg::potential_factor(q), 1e-8 * qg::potential_factor(q)) << q;
  }
  double g3, p3;
  ser.factors_q2(9.0, g3, p3);
  EXPECT_NEAR(g3 * 27, 1.0, 1e-8);
  EXPECT_NEAR(p3 * 3, 1.0, 1e-8);
}

namespace {

qg::PointSet uniform_ball(std::size_t n, double R, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  qg::PointSet s;
  while (s.size() < n) {
    const double x = u(rng), y = u(rng), z = u(rng);
    if (x * x + y * y + z * z > 1) continue;
    s.x[0].push_back(R * x); s.x[1].push_back(R * y); s.x[2].push_back(R * z);
    s.m.push_back(1.0 / static_cast<double>(n));
    s.h.push_back(R * std::cbrt(1.0 / static_cast<double>(n)));
  }
  return s;
}

/// Plummer sphere (scale radius a): centrally concentrated, density contrast > 1e4 over the sample.
qg::PointSet plummer(std::size_t n, double a, unsigned seed, double shift = 0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  qg::PointSet s;
  while (s.size() < n) {
    const double X = u(rng);
    const double r = a / std::sqrt(std::pow(X, -2.0 / 3.0) - 1.0);
    if (r > 20 * a) continue;
    const double ct = 2 * u(rng) - 1, ph = 2 * std::numbers::pi * u(rng), st = std::sqrt(1 - ct * ct);
    s.x[0].push_back(r * st * std::cos(ph) + shift); s.x[1].push_back(r * st * std::sin(ph)); s.x[2].push_back(r * ct);
    s.m.push_back(1.0 / static_cast<double>(n));
    // Smoothing length ~ local spacing: (m / rho)^(1/3) with the Plummer density.
    const double rho = 3.0 / (4 * std::numbers::pi * a * a * a) * std::pow(1 + r * r / (a * a), -2.5);
    s.h.push_back(std::cbrt(1.0 / (static_cast<double>(n) * rho)));
  }
  return s;
}

void append(qg::PointSet& a, const qg::PointSet& b) {
  for (int k = 0; k < 3; ++k) a.x[k].insert(a.x[k].end(), b.x[k].begin(), b.x[k].end());
  a.m.insert(a.m.end(), b.m.begin(), b.m.end());
  a.h.insert(a.h.end(), b.h.begin(), b.h.end());
}

/// Relative force errors |a_tree - a_direct| / |a_direct|, sorted.
std::vector<double> force_errors(const qg::PointSet& s, double theta, double alpha) {
  qg::Options opt;
  opt.G = 1;
  opt.theta = theta;
  opt.alpha = alpha;
  qg::Tree t;
  t.build(s, opt.leaf_size);
  qg::Field ft, fd;
  t.field_at_sources(opt, ft);
  std::vector<std::int64_t> self(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) self[i] = static_cast<std::int64_t>(i);
  qg::direct_sum(s, s, &self, opt, fd);
  std::vector<double> e(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    double d2 = 0, a2 = 0;
    for (int k = 0; k < 3; ++k) {
      d2 += (ft.a[k][i] - fd.a[k][i]) * (ft.a[k][i] - fd.a[k][i]);
      a2 += fd.a[k][i] * fd.a[k][i];
    }
    e[i] = std::sqrt(d2 / a2);
  }
  std::sort(e.begin(), e.end());
  return e;
}

double pct(const std::vector<double>& e, double p) { return e[static_cast<std::size_t>(p * static_cast<double>(e.size() - 1))]; }

}  // namespace

TEST(Direct, TwoPointsFarApartAreNewtonian) {
  qg::PointSet s;
  s.resize(2);
  s.x[0] = {0.0, 10.0};
  s.x[1] = {0.0, 0.0};
  s.x[2] = {0.0, 0.0};
  s.m = {2.0, 3.0};
  s.h = {1.0, 1.0};
  qg::Options opt;
  opt.G = 1;
  std::vector<std::int64_t> self{0, 1};
  qg::Field f;
  qg::direct_sum(s, s, &self, opt, f);
  EXPECT_DOUBLE_EQ(f.a[0][0], 3.0 / 100.0);
  EXPECT_DOUBLE_EQ(f.a[0][1], -2.0 / 100.0);
  EXPECT_DOUBLE_EQ(f.phi[0], -3.0 / 10.0);
  EXPECT_DOUBLE_EQ(qg::potential_energy(s, f), -6.0 / 10.0);
}

TEST(Direct, PairForcesCancel) {
  const auto s = plummer(2000, 1.0, 3);
  qg::Options opt;
  opt.G = 1;
  std::vector<std::int64_t> self(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) self[i] = static_cast<std::int64_t>(i);
  qg::Field f;
  qg::direct_sum(s, s, &self, opt, f);
  for (int k = 0; k < 3; ++k) {
    double P = 0, A = 0;
    for (std::size_t i = 0; i < s.size(); ++i) { P += s.m[i] * f.a[k][i]; A += s.m[i] * std::abs(f.a[k][i]); }
    EXPECT_LT(std::abs(P), 1e-12 * A);
  }
}

TEST(Direct, UniformSpherePotentialEnergy) {
  // W = -3/5 G M^2 / R for a uniform sphere; sampling noise and softening ~ 1% at 4000 points.
  const auto s = uniform_ball(4000, 1.0, 5);
  qg::Options opt;
  opt.G = 1;
  qg::Tree t;
  t.build(s);
  qg::Field f;
  t.field_at_sources(opt, f);
  EXPECT_NEAR(qg::potential_energy(s, f), -0.6, 0.015);
}

TEST(Tree, ForceErrorsAgainstDirectSum) {
  // Relative force error distribution per opening angle (reported); the default theta must give a
  // 99th percentile of 1e-3 or better on every distribution.
  struct Case { const char* name; qg::PointSet s; };
  std::vector<Case> cases;
  cases.push_back({"uniform", uniform_ball(6000, 1.0, 1)});
  cases.push_back({"plummer", plummer(6000, 1.0, 2)});
  auto two = plummer(3000, 0.3, 4);
  append(two, plummer(3000, 0.3, 7, 3.0));
  cases.push_back({"two-body", two});
  for (const auto& c : cases) {
    const qg::Options def;
    for (double theta : {0.3, 0.5, 0.7, 0.9})
      for (double alpha : {0.0, def.alpha}) {
        const auto e = force_errors(c.s, theta, alpha);
        std::printf("%-9s theta %.1f alpha %.0e: median %.2e  p90 %.2e  p99 %.2e  max %.2e\n", c.name, theta, alpha,
                    pct(e, 0.5), pct(e, 0.9), pct(e, 0.99), e.back());
        if (theta == def.theta && alpha == def.alpha) {
          EXPECT_LT(pct(e, 0.99), 1e-3) << c.name;
        }
      }
  }
}

TEST(Tree, ExternalTargetsWithSelfExclusionMatchSources) {
  const auto s = plummer(3000, 1.0, 9);
  qg::Options opt;
  opt.G = 1;
  qg::Tree t;
  t.build(s);
  qg::Field fs, ft;
  t.field_at_sources(opt, fs);
  std::vector<std::int64_t> self(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) self[i] = static_cast<std::int64_t>(i);
  t.field_at(s, &self, opt, ft);
  for (std::size_t i = 0; i < s.size(); ++i) {
    // Same pairs; only the grouping of targets differs (same leaves here), so agreement is tight.
    EXPECT_NEAR(ft.phi[i], fs.phi[i], 1e-3 * std::abs(fs.phi[i]));
  }
}

TEST(Tree, MomentumNearlyConserved) {
  const auto s = plummer(6000, 1.0, 11);
  qg::Options opt;
  opt.G = 1;
  qg::Tree t;
  t.build(s);
  qg::Field f;
  t.field_at_sources(opt, f);
  for (int k = 0; k < 3; ++k) {
    double P = 0, A = 0;
    for (std::size_t i = 0; i < s.size(); ++i) { P += s.m[i] * f.a[k][i]; A += s.m[i] * std::abs(f.a[k][i]); }
    EXPECT_LT(std::abs(P), 1e-3 * A);
  }
}
