// Tests for client/plot.cpp: the server's sampled reference laws interpolated in log-log, the fit, and
// the SVG (well-formed, decade ticks, the laws under their labels, a point where it belongs). The laws
// themselves are tested in tests/engine/analysis/test_scaling.cpp and, as the server samples them, in
// tests/server/test_validation.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "plot.hpp"

namespace qdstar::client {
namespace {

/// A reference law sampled as the server does (20 per decade from 1 cm), here Q = 3 (R/1 m)^1.5 J/kg
/// with NaN below 1 m.
v1::ReferenceLaw power_law(const std::string& label, const std::string& style) {
  v1::ReferenceLaw law;
  law.set_label(label);
  law.set_style(style);
  for (int i = 0; i <= 160; ++i) {
    const double r = 1e-2 * std::pow(10.0, i / 20.0);
    law.add_target_radius(r);
    law.add_qdstar(r < 1 ? std::nan("") : 3 * std::pow(r, 1.5));
  }
  return law;
}

TEST(ClientReference, InterpolatesTheServersSamplesInLogLog) {
  const v1::ReferenceLaw law = power_law("law", "ls12");
  // At a sample, and between samples (a power law is a straight line in log-log: exact to round-off).
  EXPECT_NEAR(reference_qdstar(law, 100), 3e3, 1e-9);
  EXPECT_NEAR(reference_qdstar(law, 1234.5), 3 * std::pow(1234.5, 1.5), 1e-9 * 3 * std::pow(1234.5, 1.5));
  EXPECT_NEAR(reference_qdstar(law, 1e6), 3e9, 1e-3);  // the last sample
  // Outside the samples, and next to a NaN sample: NaN (no pen stroke there).
  EXPECT_TRUE(std::isnan(reference_qdstar(law, 2e6)));
  EXPECT_TRUE(std::isnan(reference_qdstar(law, 1e-3)));
  EXPECT_TRUE(std::isnan(reference_qdstar(law, 0.5)));
  EXPECT_TRUE(std::isnan(reference_qdstar(v1::ReferenceLaw(), 10)));
}

TEST(ClientReference, Fit) {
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
  // BA99-like ranges for the axes: 3 (R/1 m)^1.5 J/kg reaches 3e9 J/kg at 1000 km.
  *c.add_references() = power_law("BA99 basalt, 3 km/s", "ba99");
  *c.add_references() = power_law("LS12 c*=1.9 <&>", "ls12");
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
  // The Q_D* axis covers the "ba99" law inside the radius axis (3 J/kg at 1 m to 3e9 at 1000 km) and
  // the points; the "ls12" law (the same numbers here) does not widen it.
  EXPECT_EQ(ax.y_min, 0);
  EXPECT_EQ(ax.y_max, 10);
  // The server's laws are drawn under their labels (escaped), each as one path, with the fit.
  EXPECT_NE(svg.find("BA99 basalt, 3 km/s"), std::string::npos);
  EXPECT_NE(svg.find("LS12 c*=1.9 &lt;&amp;&gt;"), std::string::npos);
  EXPECT_NE(svg.find("fit (gravity)"), std::string::npos);
  EXPECT_EQ(count(svg, "<path class=\"curve\""), 3);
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

TEST(ClientSvg, EmptyCurveIsWellFormed) {
  // No points, no laws: the default Q_D* decades 1e1 .. 1e8 J/kg (not a range from an empty set).
  const PlotAxes ax = plot_axes(v1::QdstarCurve());
  EXPECT_EQ(ax.y_min, 1);
  EXPECT_EQ(ax.y_max, 8);
  const std::string svg = curve_svg(v1::QdstarCurve(), v1::QueryCurveRequest());
  std::string why;
  EXPECT_TRUE(balanced(svg, why)) << why;
  EXPECT_EQ(svg.find("<circle cx"), svg.npos);
  EXPECT_EQ(svg.find("<path class=\"curve\""), svg.npos);
  EXPECT_EQ(svg.find("fit ("), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
}

}  // namespace
}  // namespace qdstar::client
