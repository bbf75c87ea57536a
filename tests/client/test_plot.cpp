// Tests for client/plot.cpp: the reference laws at 10 and 100 km against the formulas (computed here
// independently) and physics.md's evaluated numbers, and the SVG (well-formed, decade ticks, a point
// where it belongs).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "plot.hpp"

namespace qdstar::client {
namespace {

constexpr double kPi = std::numbers::pi;

/// BA99 in cgs, written out: Q0 (R/1cm)^a + B rho (R/1cm)^b erg/g, then 1 erg/g = 1e-4 J/kg.
double ba99_cgs(double radius_m, double q0, double a, double B, double b) {
  const double r_cm = radius_m * 100.0;
  return (q0 * std::pow(r_cm, a) + B * 2.7 * std::pow(r_cm, b)) * 1e-4;
}

TEST(ClientReference, Ba99At10And100Km) {
  for (const double r : {1e4, 1e5}) {
    EXPECT_NEAR(ba99_qdstar(r, 2700, kBa99Basalt3kms), ba99_cgs(r, 3.5e7, -0.38, 0.3, 1.36),
                1e-9 * ba99_cgs(r, 3.5e7, -0.38, 0.3, 1.36));
    EXPECT_NEAR(ba99_qdstar(r, 2700, kBa99Basalt5kms), ba99_cgs(r, 9.0e7, -0.36, 0.5, 1.36),
                1e-9 * ba99_cgs(r, 9.0e7, -0.36, 0.5, 1.36));
  }
  // physics.md section 5, evaluated: 1 km 555 / 994, 10 km 1.17e4 / 1.96e4, 100 km 2.68e5 / 4.47e5 J/kg.
  const auto near = [](double value, double expected, double digits) { EXPECT_NEAR(value, expected, 0.5 * digits); };
  near(ba99_qdstar(1e3, 2700, kBa99Basalt3kms), 555, 1);
  near(ba99_qdstar(1e3, 2700, kBa99Basalt5kms), 994, 1);
  near(ba99_qdstar(1e4, 2700, kBa99Basalt3kms), 1.17e4, 100);
  near(ba99_qdstar(1e4, 2700, kBa99Basalt5kms), 1.96e4, 100);
  near(ba99_qdstar(1e5, 2700, kBa99Basalt3kms), 2.68e5, 1e3);
  near(ba99_qdstar(1e5, 2700, kBa99Basalt5kms), 4.47e5, 1e3);
}

TEST(ClientReference, Ls12WorkedExample) {
  // physics.md: 100 km basalt target, head-on, mass ratio 0.01: Q*_RD = 2.2e5 (c* = 5), 9.8e4 (c* = 1.9).
  const double r = 1e5, m_t = 4.0 / 3.0 * kPi * 2700 * r * r * r, m_p = 0.01 * m_t;
  const double r_p = r * std::cbrt(0.01);
  EXPECT_NEAR(ls12_qrd_star(m_t, m_p, r, r_p, 0, kLs12SmallBodies), 2.2e5, 0.05e5);
  EXPECT_NEAR(ls12_qrd_star(m_t, m_p, r, r_p, 0, kLs12Strengthless), 9.8e4, 0.05e4);
}

/// LS12, written out from physics.md: M_lr/M_t for an impactor of mass ratio g (same density) at v, angle.
double ls12_lr_over_target(double radius, double rho, double g, double v, double angle_deg, double c_star,
                           double mubar) {
  const double G = 6.67430e-11, rho1 = 1000.0;
  const double m_t = 4.0 / 3.0 * kPi * rho * radius * radius * radius, m_p = g * m_t, m_tot = m_t + m_p;
  const double r_p = radius * std::cbrt(g);
  const double r_c1 = std::cbrt(m_tot / (4.0 / 3.0 * kPi * rho1));
  double q_star = c_star * 4.0 / 5.0 * kPi * rho1 * G * r_c1 * r_c1;
  q_star *= std::pow((g + 1) * (g + 1) / (4 * g), 2.0 / (3.0 * mubar) - 1.0);
  const double b = std::sin(angle_deg * kPi / 180.0);
  const double l = (radius + r_p) * (1 - b);
  if (l < 2 * r_p) {
    const double alpha = (3 * r_p * l * l - l * l * l) / (4 * r_p * r_p * r_p);
    const double mu = m_p * m_t / m_tot, mu_alpha = alpha * m_p * m_t / (alpha * m_p + m_t);
    q_star *= std::pow(mu / mu_alpha, 2.0 - 1.5 * mubar);
  }
  const double q_r = 0.5 * (m_p * m_t / m_tot) * v * v / m_tot;
  const double x = q_r / q_star;
  const double lr_tot = x < 1.8 ? 1 - x / 2 : 0.1 * std::pow(x / 1.8, -1.5);
  return lr_tot * m_tot / m_t;
}

TEST(ClientReference, Ls12TargetCentricQdstarAt10And100Km) {
  for (const double r : {1e4, 1e5}) {
    for (const double angle : {0.0, 45.0}) {
      for (const auto p : {kLs12Strengthless, kLs12SmallBodies}) {
        const double v = 3000;
        const double q = ls12_qdstar(r, 2700, v, angle, p);
        ASSERT_TRUE(std::isfinite(q)) << r << " " << angle;
        const double g = 2 * q / (v * v);  // Q = m_p v^2 / (2 M_t)
        EXPECT_NEAR(ls12_lr_over_target(r, 2700, g, v, angle, p.c_star, p.mubar), 0.5, 1e-9);
        EXPECT_GT(ls12_lr_over_target(r, 2700, 0.99 * g, v, angle, p.c_star, p.mubar), 0.5);
      }
    }
  }
  // A larger target is harder to disrupt; an oblique impact is weaker than head-on.
  EXPECT_GT(ls12_qdstar(1e5, 2700, 3000, 45, kLs12SmallBodies), ls12_qdstar(1e4, 2700, 3000, 45, kLs12SmallBodies));
  EXPECT_GT(ls12_qdstar(1e5, 2700, 3000, 45, kLs12SmallBodies), ls12_qdstar(1e5, 2700, 3000, 0, kLs12SmallBodies));
  // Too slow to disrupt a 1000 km body with anything up to its own mass.
  EXPECT_TRUE(std::isnan(ls12_qdstar(1e6, 2700, 100, 0, kLs12SmallBodies)));
}

TEST(ClientReference, FitAndMaterials) {
  v1::BenzAsphaugFit fit;
  EXPECT_TRUE(std::isnan(fit_qdstar(fit, 1e4)));
  fit.set_terms("gravity");
  fit.set_q0(1e9);  // ignored for a gravity-only fit
  fit.set_b_coefficient(3e-5);
  fit.set_rho0(2700);
  fit.set_b(1.36);
  EXPECT_NEAR(fit_qdstar(fit, 1e4), 3e-5 * 2700 * std::pow(1e6, 1.36), 1e-6);
  fit.set_terms("strength+gravity");
  fit.set_a(-0.4);
  EXPECT_NEAR(fit_qdstar(fit, 1e4), 1e9 * std::pow(1e6, -0.4) + 3e-5 * 2700 * std::pow(1e6, 1.36), 1e-6);
  EXPECT_EQ(material_density("ice"), 917);
  EXPECT_TRUE(std::isnan(material_density("cheese")));
}

/// Tags balance: every <x ...> has its </x>, <x .../> closes itself.
bool balanced(const std::string& svg, std::string& why) {
  std::vector<std::string> stack;
  for (std::size_t i = svg.find('<'); i != std::string::npos; i = svg.find('<', i + 1)) {
    const std::size_t end = svg.find('>', i);
    if (end == std::string::npos) return why = "unterminated tag", false;
    const std::string tag = svg.substr(i + 1, end - i - 1);
    if (tag.empty() || tag[0] == '?' || tag[0] == '!') continue;
    if (tag[0] == '/') {
      if (stack.empty() || stack.back() != tag.substr(1)) return why = "unexpected </" + tag.substr(1) + ">", false;
      stack.pop_back();
    } else if (tag.back() != '/') {
      stack.push_back(tag.substr(0, tag.find_first_of(" \n")));
    }
  }
  if (!stack.empty()) return why = "unclosed <" + stack.back() + ">", false;
  return true;
}

int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (std::size_t i = s.find(what); i != std::string::npos; i = s.find(what, i + 1)) ++n;
  return n;
}

v1::QdstarCurve sample_curve() {
  v1::QdstarCurve c;
  auto* p = c.add_points();
  p->set_target_radius(1e4);  // 10 km
  p->set_qdstar(1e4);
  p->set_qdstar_uncertainty(2e3);
  p->set_status("converged");
  p->set_particles(20000);
  auto* q = c.add_points();
  q->set_target_radius(1e5);
  q->set_qdstar(3e5);
  q->set_status("resolution-limited");
  c.mutable_fit()->set_terms("gravity");
  c.mutable_fit()->set_b_coefficient(3e-5);
  c.mutable_fit()->set_rho0(2700);
  c.mutable_fit()->set_b(1.3);
  return c;
}

TEST(ClientSvg, WellFormedWithDecadeTicks) {
  v1::QueryCurveRequest query;
  query.set_material("basalt<&>");
  query.set_speed(3000);
  query.set_angle_degrees(45);
  const std::string svg = curve_svg(sample_curve(), query);
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_EQ(svg.substr(svg.size() - 7), "</svg>\n");
  std::string why;
  EXPECT_TRUE(balanced(svg, why)) << why;
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
  EXPECT_NE(svg.find("basalt&lt;&amp;&gt;"), std::string::npos);
  // Radius axis 1e-5 .. 1e3 km: nine decades labelled.
  const PlotAxes ax = plot_axes(sample_curve());
  EXPECT_EQ(ax.x_min, -5);
  EXPECT_EQ(ax.x_max, 3);
  EXPECT_EQ(count(svg, "class=\"xtick\""), 9);
  EXPECT_EQ(count(svg, "class=\"ytick\""), ax.y_max - ax.y_min + 1);
  for (int k = -5; k <= 3; ++k) {
    EXPECT_NE(svg.find(">10<tspan dy=\"-7\" font-size=\"10\">" + std::to_string(k) + "</tspan></text>"),
              std::string::npos)
        << k;
  }
  // Q_D* axis covers BA99 (about 1e2 J/kg at its minimum, 1e7 J/kg at 1000 km) and the points.
  EXPECT_LE(ax.y_min, 2);
  EXPECT_GE(ax.y_max, 7);
  EXPECT_NE(svg.find("BA99 basalt, 3 km/s"), std::string::npos);
  EXPECT_NE(svg.find("BA99 basalt, 5 km/s"), std::string::npos);
  EXPECT_NE(svg.find("LS12 c*=1.9"), std::string::npos);
  EXPECT_NE(svg.find("LS12 c*=5"), std::string::npos);
  EXPECT_NE(svg.find("fit (gravity)"), std::string::npos);
}

TEST(ClientSvg, PointWhereItBelongs) {
  const v1::QdstarCurve curve = sample_curve();
  const std::string svg = curve_svg(curve, v1::QueryCurveRequest());
  const PlotAxes ax = plot_axes(curve);
  // Independently of PlotAxes::x/y: frame 90..790 px wide, 550 (bottom) .. 60 (top) px high.
  const double x = 90 + (std::log10(10.0) - ax.x_min) / (ax.x_max - ax.x_min) * 700;
  const double y = 550 - (std::log10(1e4) - ax.y_min) / (ax.y_max - ax.y_min) * 490;
  char expected[96];
  std::snprintf(expected, sizeof expected, "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"4\" fill=\"#222\"", x, y);
  EXPECT_NE(svg.find(expected), std::string::npos) << expected;
  EXPECT_DOUBLE_EQ(x, 615.0);  // 10 km is 6 of the 8 decades from 1e-5 km
  // The resolution-limited point is open.
  std::snprintf(expected, sizeof expected, "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"4\" fill=\"white\"", 90 + 7.0 / 8 * 700,
                550 - (std::log10(3e5) - ax.y_min) / (ax.y_max - ax.y_min) * 490);
  EXPECT_NE(svg.find(expected), std::string::npos) << expected;
  // Error bar of the first point: from Q + sigma to Q - sigma.
  std::snprintf(expected, sizeof expected, "<line x1=\"615.00\" y1=\"%.2f\" x2=\"615.00\" y2=\"%.2f\"/>", ax.y(1.2e4),
                ax.y(8e3));
  EXPECT_NE(svg.find(expected), std::string::npos) << expected;
}

TEST(ClientSvg, EmptyCurveStillShowsTheReferences) {
  const std::string svg = curve_svg(v1::QdstarCurve(), v1::QueryCurveRequest());
  std::string why;
  EXPECT_TRUE(balanced(svg, why)) << why;
  EXPECT_EQ(svg.find("<circle cx"), svg.npos);
  EXPECT_NE(svg.find("BA99 basalt, 3 km/s"), std::string::npos);
  EXPECT_EQ(svg.find("fit ("), std::string::npos);
}

}  // namespace
}  // namespace qdstar::client
