// qdstar engine: the BA99 gravity-regime fit and the reference laws of a Q_D* curve (qdstar_curve.hpp).
#include "analysis/qdstar_curve.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "analysis/line_fit.hpp"
#include "analysis/scaling.hpp"
#include "core/error.hpp"

namespace qdstar::analysis {

std::vector<long> next_lower_resolution(const std::vector<double>& radius, const std::vector<long long>& particles,
                                        const std::vector<std::string>& group, double rel_tol) {
  const std::size_t n = std::min({radius.size(), particles.size(), group.size()});
  std::vector<long> lower(n, -1);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      const bool same = group[j] == group[i] &&
                        std::abs(radius[j] - radius[i]) <= rel_tol * std::max(std::abs(radius[i]), std::abs(radius[j]));
      if (!same || particles[j] >= particles[i]) continue;
      if (lower[i] < 0 || particles[j] >= particles[static_cast<std::size_t>(lower[i])]) lower[i] = static_cast<long>(j);
    }
  return lower;
}

Ba99GravityFit ba99_gravity_fit(const std::vector<double>& radius, const std::vector<double>& qdstar, double rho0) {
  Ba99GravityFit f;
  std::vector<double> lx, ly;
  for (std::size_t i = 0; i < radius.size() && i < qdstar.size(); ++i)
    if (qdstar[i] > 0 && radius[i] > 0) {
      lx.push_back(std::log(radius[i] / 0.01));  // R in units of 1 cm, as BA99 write it
      ly.push_back(std::log(qdstar[i]));
    }
  std::vector<double> ux = lx;
  std::sort(ux.begin(), ux.end());
  ux.erase(std::unique(ux.begin(), ux.end(), [](double a, double b) { return std::abs(a - b) < 1e-9; }), ux.end());
  if (ux.size() < 2 || !(rho0 > 0)) return f;
  const Line L = least_squares(lx, ly);
  if (!L.valid) return f;
  f.valid = true;
  f.points = L.n;
  f.b = L.b;
  f.rho0 = rho0;
  f.B = std::exp(L.a) / rho0;
  const double n = static_cast<double>(L.n);
  f.rms_log_residual = std::sqrt(L.ssr / n);
  f.b_uncertainty = L.n > 2 ? std::sqrt(L.s2 / L.sxx) : std::numeric_limits<double>::quiet_NaN();
  return f;
}

std::vector<ReferenceLaw> reference_laws(double rho, double speed, double angle_degrees, double r_top) {
  std::vector<ReferenceLaw> out;
  const int samples = static_cast<int>(std::ceil(20 * std::log10(r_top / 1e-2)));
  const auto law = [&](const std::string& label, const char* style, const auto& q_of_radius) {
    ReferenceLaw r;
    r.label = label;
    r.style = style;
    for (int i = 0; i <= samples; ++i) {
      const double radius = 1e-2 * std::pow(r_top / 1e-2, static_cast<double>(i) / samples);
      double q = std::numeric_limits<double>::quiet_NaN();
      try { q = q_of_radius(radius); } catch (const InvalidInput&) {}  // LS12: no impactor up to M_t halves it
      r.target_radius.push_back(radius);
      r.qdstar.push_back(q);
    }
    out.push_back(std::move(r));
  };
  law("BA99 basalt, 3 km/s", "ba99", [](double r) { return ba99_qdstar(r, 2700, kBa99Basalt3kms); });
  law("BA99 basalt, 5 km/s", "ba99", [](double r) { return ba99_qdstar(r, 2700, kBa99Basalt5kms); });
  if (rho > 0) {
    const double angle = angle_degrees * std::numbers::pi / 180;
    char label[160];
    for (const auto& [p, what] : {std::pair{kLs12Strengthless, "strengthless"}, std::pair{kLs12SmallBodies, "small bodies"}}) {
      std::snprintf(label, sizeof label, "LS12 c*=%.2g (%s), %.4g m/s, %.3g\u00b0", p.c_star, what, speed, angle_degrees);
      law(label, "ls12", [&, p = p](double r) { return ls12_qdstar_target(r, rho, speed, angle, p.c_star, p.mubar); });
    }
  }
  return out;
}

}  // namespace qdstar::analysis
