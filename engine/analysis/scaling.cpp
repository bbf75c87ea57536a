// qdstar engine: reference catastrophic-disruption laws (see scaling.hpp for the formulas and papers).
#include "analysis/scaling.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "core/error.hpp"
#include "gravity/gravity.hpp"

namespace qdstar::analysis {
namespace {

void require_positive(const char* field, double v) {
  if (!(v > 0) || !std::isfinite(v)) throw InvalidInput(field, "must be a finite number > 0, got " + std::to_string(v));
}

void require_angle(double angle_rad) {
  if (!(angle_rad >= 0 && angle_rad <= 0.5 * std::numbers::pi))
    throw InvalidInput("angle", "must lie in [0, pi/2] rad, got " + std::to_string(angle_rad));
}

double sphere_radius(double mass, double rho) { return std::cbrt(3.0 * mass / (4.0 * std::numbers::pi * rho)); }

}  // namespace

double specific_impact_energy(double m_impactor, double m_target, double speed) {
  return 0.5 * m_impactor * speed * speed / m_target;
}

double reduced_specific_impact_energy(double m_impactor, double m_target, double speed) {
  const double m_total = m_impactor + m_target;
  const double mu = m_impactor * m_target / m_total;
  return 0.5 * mu * speed * speed / m_total;
}

double ba99_qdstar(double radius_m, double rho_kg_m3, const Ba99Params& p) {
  require_positive("radius", radius_m);
  require_positive("rho", rho_kg_m3);
  constexpr double kErgPerGram = 1e-4;  // J/kg
  const double r_cm = radius_m * 100.0;
  const double rho_cgs = rho_kg_m3 * 1e-3;  // g/cm^3
  return (p.q0 * std::pow(r_cm, p.a) + p.B * rho_cgs * std::pow(r_cm, p.b)) * kErgPerGram;
}

double ls12_qrd_star_equal_mass(double m_total, double c_star) {
  require_positive("m_total", m_total);
  const double r_c1 = sphere_radius(m_total, kLs12Rho1);
  return c_star * 0.8 * std::numbers::pi * kLs12Rho1 * gravity::kG * r_c1 * r_c1;
}

double ls12_qrd_star_head_on(double m_target, double m_impactor, const Ls12Params& p) {
  require_positive("m_target", m_target);
  require_positive("m_impactor", m_impactor);
  require_positive("mubar", p.mubar);
  const double g = m_impactor / m_target;
  const double factor = std::pow((g + 1.0) * (g + 1.0) / (4.0 * g), 2.0 / (3.0 * p.mubar) - 1.0);
  return ls12_qrd_star_equal_mass(m_target + m_impactor, p.c_star) * factor;
}

double ls12_interacting_fraction(double r_target, double r_impactor, double angle_rad) {
  require_positive("r_target", r_target);
  require_positive("r_impactor", r_impactor);
  require_angle(angle_rad);
  const double l = (r_target + r_impactor) * (1.0 - std::sin(angle_rad));
  if (l >= 2.0 * r_impactor) return 1.0;
  return (3.0 * r_impactor * l * l - l * l * l) / (4.0 * r_impactor * r_impactor * r_impactor);
}

double ls12_angle_factor(double m_target, double m_impactor, double r_target, double r_impactor,
                         double angle_rad, double mubar) {
  require_positive("m_target", m_target);
  require_positive("m_impactor", m_impactor);
  const double alpha = ls12_interacting_fraction(r_target, r_impactor, angle_rad);
  if (alpha >= 1.0) return 1.0;
  // alpha = 0 (a grazing miss, b = 1) has no interacting mass: the factor is infinite.
  const double mu = m_impactor * m_target / (m_impactor + m_target);
  const double mu_alpha = alpha * m_impactor * m_target / (alpha * m_impactor + m_target);
  return std::pow(mu / mu_alpha, 2.0 - 1.5 * mubar);
}

double ls12_qrd_star(double m_target, double m_impactor, double r_target, double r_impactor,
                     double angle_rad, const Ls12Params& p) {
  return ls12_qrd_star_head_on(m_target, m_impactor, p) *
         ls12_angle_factor(m_target, m_impactor, r_target, r_impactor, angle_rad, p.mubar);
}

double ls12_lr_fraction(double q_r, double qrd_star_prime) {
  require_positive("qrd_star", qrd_star_prime);
  const double x = q_r / qrd_star_prime;
  if (x < 1.8) return 1.0 - 0.5 * x;
  return 0.1 * std::pow(x / 1.8, -1.5);
}

double ls12_qdstar_target(double target_radius, double rho, double speed, double angle_rad, double c_star,
                          double mubar) {
  require_positive("target_radius", target_radius);
  require_positive("rho", rho);
  require_positive("speed", speed);
  require_positive("c_star", c_star);
  require_positive("mubar", mubar);
  require_angle(angle_rad);
  const Ls12Params p{c_star, mubar};
  const double m_t = 4.0 / 3.0 * std::numbers::pi * rho * target_radius * target_radius * target_radius;
  // excess(s) = M_lr/M_t - 1/2 for m_p = M_t e^s; > 0 for a small impactor.
  const auto excess = [&](double s) {
    const double g = std::exp(s);
    const double m_p = g * m_t;
    const double r_p = target_radius * std::cbrt(g);
    const double q_r = reduced_specific_impact_energy(m_p, m_t, speed);
    const double q_star = ls12_qrd_star(m_t, m_p, target_radius, r_p, angle_rad, p);
    return ls12_lr_fraction(q_r, q_star) * (1.0 + g) - 0.5;
  };
  // The first sign change on a grid in s = ln g over [ln 1e-12, 0], then bisection inside it.
  constexpr int kGrid = 240;
  const double s_lo = std::log(1e-12);
  double a = s_lo, fa = excess(a);
  for (int k = 1; k <= kGrid; ++k) {
    double b = s_lo * (1.0 - static_cast<double>(k) / kGrid);
    const double fb = excess(b);
    if (fa > 0 && fb <= 0) {
      for (int it = 0; it < 200 && b - a > 1e-14; ++it) {
        const double mid = 0.5 * (a + b);
        (excess(mid) > 0 ? a : b) = mid;
      }
      const double g = std::exp(0.5 * (a + b));
      return specific_impact_energy(g * m_t, m_t, speed);
    }
    a = b;
    fa = fb;
  }
  throw InvalidInput("speed", "no impactor up to the target's mass halves the target at " +
                                  std::to_string(speed) + " m/s (LS12 law); raise the speed");
}

}  // namespace qdstar::analysis
