// qdstar client: reference disruption laws and the SVG plot of a Q_D* curve.
#include "plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <vector>

namespace qdstar::client {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = std::numbers::pi;

std::string fixed(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

/// "10" with the exponent raised: 10<tspan>k</tspan>.
std::string decade_label(int k) { return "10<tspan dy=\"-7\" font-size=\"10\">" + std::to_string(k) + "</tspan>"; }

/// <line .../> from (x1, y1) to (x2, y2), px.
std::string svg_line(double x1, double y1, double x2, double y2, const std::string& attributes = "") {
  return "<line x1=\"" + fixed(x1) + "\" y1=\"" + fixed(y1) + "\" x2=\"" + fixed(x2) + "\" y2=\"" + fixed(y2) + "\"" +
         (attributes.empty() ? "" : " " + attributes) + "/>";
}

/// <text x y ...>content</text> (content is SVG, already escaped).
std::string svg_text(double x, double y, const std::string& content, const std::string& attributes = "") {
  return "<text x=\"" + fixed(x) + "\" y=\"" + fixed(y) + "\"" + (attributes.empty() ? "" : " " + attributes) + ">" +
         content + "</text>";
}

struct Series {
  std::string label;
  std::string style;  ///< stroke attributes
};

}  // namespace

double reference_qdstar(const v1::ReferenceLaw& law, double radius_m) {
  const int n = std::min(law.target_radius_size(), law.qdstar_size());
  if (n < 2 || !(radius_m > 0)) return kNaN;
  const auto& r = law.target_radius();
  if (!(radius_m >= r[0] * (1 - 1e-9)) || !(radius_m <= r[n - 1] * (1 + 1e-9))) return kNaN;
  const auto it = std::upper_bound(r.begin(), r.begin() + n, radius_m);
  const int k = std::clamp(static_cast<int>(it - r.begin()), 1, n - 1);
  const double r0 = r[k - 1], r1 = r[k], q0 = law.qdstar(k - 1), q1 = law.qdstar(k);
  if (!(r0 > 0) || !(r1 > r0) || !(q0 > 0) || !(q1 > 0)) return kNaN;
  const double w = std::log(radius_m / r0) / std::log(r1 / r0);  // linear in log-log
  return std::exp((1 - w) * std::log(q0) + w * std::log(q1));
}

double fit_qdstar(const v1::BenzAsphaugFit& f, double radius_m) {
  if (f.terms().empty() || !(radius_m > 0)) return kNaN;
  const double r_cm = radius_m * 100.0;
  const double strength = f.terms() == "gravity" ? 0.0 : f.q0() * std::pow(r_cm, f.a());
  return strength + f.b_coefficient() * f.rho0() * std::pow(r_cm, f.b());
}

double PlotAxes::x(double radius_km) const {
  return kLeft + (std::log10(radius_km) - x_min) / (x_max - x_min) * (kRight - kLeft);
}

double PlotAxes::y(double q) const { return kBottom - (std::log10(q) - y_min) / (y_max - y_min) * (kBottom - kTop); }

PlotAxes plot_axes(const v1::QdstarCurve& curve) {
  PlotAxes axes;
  double r_lo = 1e-5, r_hi = 1e3;  // km: 1 cm to 1000 km
  double q_lo = std::numeric_limits<double>::infinity(), q_hi = 0;
  const auto include = [&](double q) {
    if (std::isfinite(q) && q > 0) {
      q_lo = std::min(q_lo, q);
      q_hi = std::max(q_hi, q);
    }
  };
  for (const auto& p : curve.points()) {
    if (!(p.target_radius() > 0) || !(p.qdstar() > 0)) continue;
    r_lo = std::min(r_lo, p.target_radius() / 1e3);
    r_hi = std::max(r_hi, p.target_radius() / 1e3);
    include(p.qdstar() + p.qdstar_uncertainty());
    include(p.qdstar() - p.qdstar_uncertainty());
  }
  axes.x_min = static_cast<int>(std::floor(std::log10(r_lo)));
  axes.x_max = static_cast<int>(std::ceil(std::log10(r_hi)));
  for (const auto& law : curve.references()) {
    if (law.style() != "ba99") continue;
    for (int i = 0; i < std::min(law.target_radius_size(), law.qdstar_size()); ++i) {
      const double r_km = law.target_radius(i) / 1e3;
      if (r_km >= std::pow(10.0, axes.x_min) && r_km <= std::pow(10.0, axes.x_max)) include(law.qdstar(i));
    }
  }
  if (!(q_hi > 0)) return axes;  // nothing to show: the default decades (1e1 .. 1e8 J/kg)
  axes.y_min = static_cast<int>(std::floor(std::log10(q_lo)));
  axes.y_max = static_cast<int>(std::ceil(std::log10(q_hi)));
  if (axes.y_max - axes.y_min < 2) axes.y_max = axes.y_min + 2;
  axes.y_min = std::max(axes.y_min, axes.y_max - 16);
  return axes;
}

std::string curve_svg(const v1::QdstarCurve& curve, const v1::QueryCurveRequest& query) {
  const PlotAxes ax = plot_axes(curve);
  const double l = PlotAxes::kLeft, r = PlotAxes::kRight, t = PlotAxes::kTop, b = PlotAxes::kBottom;
  std::string s;
  s += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  s += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + fixed(PlotAxes::kWidth) + "\" height=\"" +
       fixed(PlotAxes::kHeight) + "\" viewBox=\"0 0 " + fixed(PlotAxes::kWidth) + " " + fixed(PlotAxes::kHeight) +
       "\" font-family=\"Helvetica, Arial, sans-serif\" font-size=\"13\">\n";
  s += "<rect x=\"0\" y=\"0\" width=\"" + fixed(PlotAxes::kWidth) + "\" height=\"" + fixed(PlotAxes::kHeight) +
       "\" fill=\"white\"/>\n";
  s += "<defs><clipPath id=\"frame\"><rect x=\"" + fixed(l) + "\" y=\"" + fixed(t) + "\" width=\"" + fixed(r - l) +
       "\" height=\"" + fixed(b - t) + "\"/></clipPath></defs>\n";

  // Title.
  const std::string material = query.material().empty() && curve.points_size() > 0 ? curve.points(0).material()
                                                                                    : query.material();
  char numbers[96];
  std::snprintf(numbers, sizeof numbers, "v = %.4g m/s, %.3g&#176; from head-on", query.speed(), query.angle_degrees());
  const std::string title = "Q<tspan dy=\"4\" font-size=\"11\">D</tspan><tspan dy=\"-4\">*</tspan> of " +
                            xml_escape(material) + " targets: " + numbers +
                            (query.particles() > 0 ? ", " + std::to_string(query.particles()) + " particles" : "");
  s += svg_text(0.5 * (l + r), 28, title, "text-anchor=\"middle\" font-size=\"16\"") + "\n";

  // Grid, ticks and labels: decades (with minor ticks at 2..9), km below and cm above; J/kg on the left
  // and erg/g on the right.
  s += "<g stroke=\"#ddd\" stroke-width=\"0.6\">\n";
  for (int k = ax.x_min + 1; k < ax.x_max; ++k) {
    s += svg_line(ax.x(std::pow(10.0, k)), t, ax.x(std::pow(10.0, k)), b) + "\n";
  }
  for (int k = ax.y_min + 1; k < ax.y_max; ++k) {
    s += svg_line(l, ax.y(std::pow(10.0, k)), r, ax.y(std::pow(10.0, k))) + "\n";
  }
  s += "</g>\n<g stroke=\"black\" stroke-width=\"1\">\n";
  for (int k = ax.x_min; k <= ax.x_max; ++k) {
    for (int m = 1; m <= (k < ax.x_max ? 9 : 1); ++m) {
      const double x = ax.x(m * std::pow(10.0, k));
      const double len = m == 1 ? 8 : 4;
      s += svg_line(x, b, x, b - len) + svg_line(x, t, x, t + len) + "\n";
    }
  }
  for (int k = ax.y_min; k <= ax.y_max; ++k) {
    for (int m = 1; m <= (k < ax.y_max ? 9 : 1); ++m) {
      const double y = ax.y(m * std::pow(10.0, k));
      const double len = m == 1 ? 8 : 4;
      s += svg_line(l, y, l + len, y) + svg_line(r, y, r - len, y) + "\n";
    }
  }
  s += "</g>\n";
  s += "<rect x=\"" + fixed(l) + "\" y=\"" + fixed(t) + "\" width=\"" + fixed(r - l) + "\" height=\"" + fixed(b - t) +
       "\" fill=\"none\" stroke=\"black\" stroke-width=\"1.2\"/>\n";
  s += "<g text-anchor=\"middle\">\n";
  for (int k = ax.x_min; k <= ax.x_max; ++k) {
    const double x = ax.x(std::pow(10.0, k));
    s += svg_text(x, b + 22, decade_label(k), "class=\"xtick\"") +
         svg_text(x, t - 8, decade_label(k + 5), "class=\"xtick-cm\" font-size=\"11\" fill=\"#555\"") + "\n";
  }
  s += "</g>\n<g>\n";
  for (int k = ax.y_min; k <= ax.y_max; ++k) {
    const double y = ax.y(std::pow(10.0, k)) + 5;
    s += svg_text(l - 10, y, decade_label(k), "class=\"ytick\" text-anchor=\"end\"") +
         svg_text(r + 10, y, decade_label(k + 4), "class=\"ytick-erg\" font-size=\"11\" fill=\"#555\"") + "\n";
  }
  s += "</g>\n";
  s += svg_text(0.5 * (l + r), b + 50, "target radius R [km]  (top: cm)", "text-anchor=\"middle\"") + "\n";
  s += "<text transform=\"translate(28 " + fixed(0.5 * (t + b)) +
       ") rotate(-90)\" text-anchor=\"middle\">Q<tspan dy=\"4\" font-size=\"11\">D</tspan><tspan dy=\"-4\">*</tspan> "
       "[J/kg]</text>\n";
  s += "<text transform=\"translate(" + fixed(PlotAxes::kWidth - 18) + " " + fixed(0.5 * (t + b)) +
       ") rotate(90)\" text-anchor=\"middle\" fill=\"#555\">[erg/g]</text>\n";

  // Curves, sampled in log R over the axis, clipped to the frame.
  std::vector<Series> legend;
  const auto path = [&](const auto& q_of_radius_m, const Series& series) {
    std::string d;
    bool pen_down = false;
    constexpr int kSamples = 240;
    for (int i = 0; i <= kSamples; ++i) {
      const double r_km = std::pow(10.0, ax.x_min + (ax.x_max - ax.x_min) * static_cast<double>(i) / kSamples);
      const double q = q_of_radius_m(r_km * 1e3);
      if (!std::isfinite(q) || !(q > 0)) {
        pen_down = false;
        continue;
      }
      d += (pen_down ? " L" : " M") + fixed(ax.x(r_km)) + "," + fixed(std::clamp(ax.y(q), -1e4, 1e4));
      pen_down = true;
    }
    if (d.empty()) return;
    s += "<path class=\"curve\" d=\"" + d.substr(1) + "\" fill=\"none\" " + series.style +
         " clip-path=\"url(#frame)\"/>\n";
    legend.push_back(series);
  };
  // The server's reference laws: BA99 dashed blue, LS12 dashed green (c* = 1.9 long dashes, 5 dots).
  int n_ba99 = 0, n_ls12 = 0;
  for (const auto& law : curve.references()) {
    const bool ba99 = law.style() == "ba99";
    const int k = ba99 ? n_ba99++ : n_ls12++;
    const std::string style = ba99 ? (k == 0 ? "stroke=\"#1f77b4\" stroke-width=\"1.6\" stroke-dasharray=\"8 4\""
                                             : "stroke=\"#6baed6\" stroke-width=\"1.6\" stroke-dasharray=\"2 3 8 3\"")
                                   : (k == 0 ? "stroke=\"#2ca02c\" stroke-width=\"1.6\" stroke-dasharray=\"6 3\""
                                             : "stroke=\"#2ca02c\" stroke-width=\"1.6\" stroke-dasharray=\"1.5 3\"");
    path([&](double r_m) { return reference_qdstar(law, r_m); }, {xml_escape(law.label()), style});
  }
  if (!curve.fit().terms().empty()) {
    path([&](double r_m) { return fit_qdstar(curve.fit(), r_m); },
         {"fit (" + xml_escape(curve.fit().terms()) + ")", "stroke=\"#d62728\" stroke-width=\"2\""});
  }

  // Points with 1-sigma error bars.
  bool any_converged = false, any_limited = false;
  s += "<g stroke=\"#222\" stroke-width=\"1.2\">\n";
  for (const auto& p : curve.points()) {
    if (!(p.target_radius() > 0) || !(p.qdstar() > 0)) continue;  // not on log axes
    const double x = ax.x(p.target_radius() / 1e3);
    const double y = ax.y(p.qdstar());
    const double sigma = std::max(p.qdstar_uncertainty(), 0.0);
    if (sigma > 0) {
      const double lo = p.qdstar() - sigma > 0 ? ax.y(p.qdstar() - sigma) : b;
      s += svg_line(x, ax.y(p.qdstar() + sigma), x, std::min(lo, b)) + "\n";
    }
    const bool converged = p.status() != "resolution-limited";
    (converged ? any_converged : any_limited) = true;
    s += "<circle cx=\"" + fixed(x) + "\" cy=\"" + fixed(y) + "\" r=\"4\" fill=\"" + (converged ? "#222" : "white") +
         "\"><title>R = " + xml_escape(std::to_string(p.target_radius())) +
         " m, Q_D* = " + xml_escape(std::to_string(p.qdstar())) + " J/kg, " + xml_escape(p.status()) + ", " +
         std::to_string(p.particles()) + " particles</title></circle>\n";
  }
  s += "</g>\n";

  // Legend (top left: above the strength regime of BA99, where the plot is empty).
  const double lx = l + 14, ly = t + 14, row = 18;
  const int entries = static_cast<int>(legend.size()) + (any_converged ? 1 : 0) + (any_limited ? 1 : 0);
  s += "<g class=\"legend\">\n<rect x=\"" + fixed(lx - 6) + "\" y=\"" + fixed(ly - 6) + "\" width=\"330\" height=\"" +
       fixed(entries * row + 8) + "\" fill=\"white\" fill-opacity=\"0.85\" stroke=\"#999\"/>\n";
  double yy = ly + 8;
  const auto marker_entry = [&](const char* fill, const char* text) {
    s += "<circle cx=\"" + fixed(lx + 14) + "\" cy=\"" + fixed(yy) + "\" r=\"4\" fill=\"" + fill +
         "\" stroke=\"#222\"/>" + svg_text(lx + 40, yy + 4, text) + "\n";
    yy += row;
  };
  if (any_converged) marker_entry("#222", "qdstar runs, converged");
  if (any_limited) marker_entry("white", "qdstar runs, resolution-limited");
  for (const auto& e : legend) {
    s += svg_line(lx, yy, lx + 30, yy, e.style) + svg_text(lx + 40, yy + 4, e.label) + "\n";
    yy += row;
  }
  s += "</g>\n</svg>\n";
  return s;
}

}  // namespace qdstar::client
