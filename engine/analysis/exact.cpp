// qdstar engine: exact reference solutions (see exact.hpp for the formulas and references).
#include "analysis/exact.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "core/error.hpp"

namespace qdstar::analysis {

FlowSample shock_tube_exact(const riemann::State& left, const riemann::State& right, double gamma,
                            double x0, double x, double t) {
  if (!(t > 0)) {
    const riemann::State& k = x <= x0 ? left : right;
    return {k.rho, k.u, k.p};
  }
  const riemann::ExactSolution sol(left, right, gamma);
  const riemann::Sample s = sol.at((x - x0) / t);
  return {s.rho, s.u, s.p};
}

// ---------------------------------------------------------------------------------------------
// Noh. Derivation: a stagnant (v = 0) region grows behind a shock at r_s = D t. Pre-shock, every
// element keeps v = -1, so the element now at r started at r + t and the d-dimensional volume
// change gives rho = ((r + t)/r)^(d-1). Just ahead of the shock rho_1 = ((g+1)/(g-1))^(d-1) once
// D = (g-1)/2 (below). Rankine-Hugoniot in the shock frame, with v_1 = -1, v_2 = 0, p_1 = 0:
//   mass:     rho_1 (1 + D) = rho_2 D
//   momentum: p_2 = rho_1 (1 + D) (v_2 - v_1) = rho_1 (1 + D)
//   energy:   e_2 = 1/2 (the whole kinetic energy per unit mass is thermalised)
// and a strong shock compresses by (g+1)/(g-1) = (1 + D)/D, hence D = (g-1)/2,
// rho_2 = ((g+1)/(g-1))^d and p_2 = (g-1) rho_2 e_2 = (g+1)/2 ((g+1)/(g-1))^(d-1).

double noh_shock_radius(double gamma, double t) { return 0.5 * (gamma - 1.0) * t; }

FlowSample noh_exact(int d, double gamma, double r, double t) {
  if (d < 1 || d > 3) return {};
  r = std::abs(r);
  if (!(t > 0)) return {1.0, r > 0 ? -1.0 : 0.0, 0.0};
  const double ratio = (gamma + 1.0) / (gamma - 1.0);
  if (r <= noh_shock_radius(gamma, t)) {
    const double rho1 = std::pow(ratio, d - 1);
    return {rho1 * ratio, 0.0, 0.5 * (gamma + 1.0) * rho1};
  }
  return {std::pow(1.0 + t / r, d - 1), -1.0, 0.0};
}

// ---------------------------------------------------------------------------------------------
// Sedov-Taylor. With lambda = r/R(t), R = A t^alpha, alpha = 2/(d+2), U = alpha R/t and
// v = U f, rho = rho0 g, p = rho0 U^2 h, the Euler equations (mass, momentum, entropy) become,
// with w = f - lambda, a = (alpha - 1)/alpha = -d/2, n = d - 1 and ' = d/dlambda:
//   w g'/g + f' + n f/lambda = 0
//   a f + w f' + h'/g = 0
//   2a + w (h'/h - gamma g'/g) = 0.
// In V = f/lambda and Z = h/(g lambda^2), with s = ln(lambda), they are autonomous, and the energy
// integral (the energy inside lambda R is constant in time, so the energy flux through the moving
// sphere vanishes: (g f^2/2 + h/(gamma-1)) (f - lambda) + h f = 0) gives
//   Z = (gamma-1) V^2 (1-V) / (2 (gamma V - 1)).
// Writing eps = V - 1/gamma and B = V (1 + d (gamma-1)/2) - (1 + d/2), and cancelling eps
// analytically (no loss of precision as V -> 1/gamma):
//   dV/ds     = G eps,  G = V B / ((1-V) eps - (gamma-1) V^2 / 2)
//   dln g/ds  = (G eps + d V) / (1 - V)
//   dln h/ds  = gamma (G eps + d eps) / (1 - V)
// and tau = ln(eps) is integrated as the independent variable: d s/d tau = 1/G, d ln g/d tau =
// (dln g/ds)/G, ... All right-hand sides depend on tau alone, so this is a quadrature. For
// 1 < gamma < 3, B < 0 and the denominator of G < 0 on [1/gamma, 2/(gamma+1)], so G > 0 and s
// decreases monotonically with tau towards the centre, where G -> 2 + d/(gamma-1), i.e.
// V - 1/gamma ~ lambda^(2 + d/(gamma-1)), g ~ lambda^(d/(gamma-1)), h -> const.

namespace {

struct SedovDerivs {
  double G;      ///< d tau/ds
  double Vs;     ///< dV/ds
  double lgs;    ///< d ln g/ds
  double lhs;    ///< d ln h/ds
};

SedovDerivs sedov_derivs(double eps, double gamma, int d) {
  const double V = 1.0 / gamma + eps;
  const double B = V * (1.0 + 0.5 * d * (gamma - 1.0)) - (1.0 + 0.5 * d);
  const double G = V * B / ((1.0 - V) * eps - 0.5 * (gamma - 1.0) * V * V);
  const double Vs = G * eps;
  return {G, Vs, (Vs + d * V) / (1.0 - V), gamma * (Vs + d * eps) / (1.0 - V)};
}

double omega(int d) {
  switch (d) {
    case 1: return 2.0;
    case 2: return 2.0 * std::numbers::pi;
    default: return 4.0 * std::numbers::pi;
  }
}

}  // namespace

SedovSolution::SedovSolution(int d, double gamma, double E, double rho) : d_(d), gamma_(gamma), E_(E), rho_(rho) {
  if (d < 1 || d > 3) throw InvalidInput("sedov.dimension", "must be 1, 2 or 3, got " + std::to_string(d));
  if (!(gamma > 1.0 && gamma < 3.0)) throw InvalidInput("sedov.gamma", "must be in (1, 3)");
  if (!(E > 0)) throw InvalidInput("sedov.energy", "must be > 0");
  if (!(rho > 0)) throw InvalidInput("sedov.density", "must be > 0");

  // State along tau: s = ln lambda, ln g, ln h, and the energy integral I (from the shock inwards).
  using Y = std::array<double, 4>;
  auto rhs = [&](double tau, const Y& y) {
    const double eps = std::exp(tau);
    const SedovDerivs q = sedov_derivs(eps, gamma, d);
    const double lam = std::exp(y[0]);
    const double V = 1.0 / gamma + eps;
    const double f = lam * V, g = std::exp(y[1]), h = std::exp(y[2]);
    // dI/dlambda = (g f^2/2 + h/(gamma-1)) lambda^(d-1); dlambda/dtau = lambda / G.
    const double dI = (0.5 * g * f * f + h / (gamma - 1.0)) * std::pow(lam, d) / q.G;
    return Y{1.0 / q.G, q.lgs / q.G, q.lhs / q.G, dI};
  };
  auto store = [&](double tau, const Y& y) {
    const double eps = std::exp(tau);
    const SedovDerivs q = sedov_derivs(eps, gamma, d);
    s_.push_back(y[0]);
    V_.push_back(1.0 / gamma + eps);
    lg_.push_back(y[1]);
    lh_.push_back(y[2]);
    Vs_.push_back(q.Vs);
    lgs_.push_back(q.lgs);
    lhs_.push_back(q.lhs);
  };

  const double Vsh = 2.0 / (gamma + 1.0);
  double tau = std::log(Vsh - 1.0 / gamma);
  Y y{0.0, std::log((gamma + 1.0) / (gamma - 1.0)), std::log(2.0 / (gamma + 1.0)), 0.0};
  store(tau, y);
  // RK4 in tau, steps limited to 0.05 in tau and 0.002 in s; inwards until lambda < 1e-7.
  const double s_end = std::log(1e-7);
  while (y[0] > s_end) {
    const double G = sedov_derivs(std::exp(tau), gamma, d).G;
    const double dt = -std::min(0.05, 0.002 * G);
    auto add = [](const Y& a, const Y& b, double c) {
      return Y{a[0] + c * b[0], a[1] + c * b[1], a[2] + c * b[2], a[3] + c * b[3]};
    };
    const Y k1 = rhs(tau, y);
    const Y k2 = rhs(tau + 0.5 * dt, add(y, k1, 0.5 * dt));
    const Y k3 = rhs(tau + 0.5 * dt, add(y, k2, 0.5 * dt));
    const Y k4 = rhs(tau + dt, add(y, k3, dt));
    for (int i = 0; i < 4; ++i) y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    tau += dt;
    store(tau, y);
  }
  // Stored from the shock inwards; reverse so that s increases.
  for (auto* v : {&s_, &V_, &lg_, &lh_, &Vs_, &lgs_, &lhs_}) std::reverse(v->begin(), v->end());
  // y[3] was accumulated with dtau < 0 from the shock: flip the sign. The part below lambda = 1e-7
  // is O(1e-7^d) of the total and dropped.
  energy_integral_ = -y[3];
  const double alpha = 2.0 / (d + 2.0);
  xi0_ = std::pow(1.0 / (alpha * alpha * omega(d) * energy_integral_), 1.0 / (d + 2.0));
}

double SedovSolution::shock_radius(double t) const {
  if (!(t > 0)) return 0.0;
  return xi0_ * std::pow(E_ * t * t / rho_, 1.0 / (d_ + 2.0));
}

double SedovSolution::shock_speed(double t) const {
  if (!(t > 0)) return 0.0;
  return 2.0 / (d_ + 2.0) * shock_radius(t) / t;
}

SedovSolution::Profile SedovSolution::profile(double lambda) const {
  lambda = std::min(lambda, 1.0);
  if (!(lambda > 0)) return {0.0, 0.0, std::exp(lh_[0])};
  const double s = std::log(lambda);
  if (s <= s_[0]) {
    // Central power laws: V and h constant (their corrections are O(lambda^(2 + d/(gamma-1)))),
    // ln g linear in s.
    return {lambda * V_[0], std::exp(lg_[0] + lgs_[0] * (s - s_[0])), std::exp(lh_[0])};
  }
  const auto it = std::upper_bound(s_.begin(), s_.end(), s);
  std::size_t k = static_cast<std::size_t>(it - s_.begin());
  k = std::clamp<std::size_t>(k, 1, s_.size() - 1) - 1;
  const double ds = s_[k + 1] - s_[k];
  const double x = (s - s_[k]) / ds;
  // Cubic Hermite basis on [s_k, s_k+1].
  const double x2 = x * x, x3 = x2 * x;
  const double h00 = 2 * x3 - 3 * x2 + 1, h10 = x3 - 2 * x2 + x, h01 = -2 * x3 + 3 * x2, h11 = x3 - x2;
  auto interp = [&](const std::vector<double>& q, const std::vector<double>& qs) {
    return h00 * q[k] + h10 * ds * qs[k] + h01 * q[k + 1] + h11 * ds * qs[k + 1];
  };
  return {lambda * interp(V_, Vs_), std::exp(interp(lg_, lgs_)), std::exp(interp(lh_, lhs_))};
}

FlowSample SedovSolution::at(double r, double t) const {
  r = std::abs(r);
  const double R = shock_radius(t);
  if (!(t > 0) || r > R) return {rho_, 0.0, 0.0};
  const double U = shock_speed(t);
  const Profile q = profile(r / R);
  return {rho_ * q.g, U * q.f, rho_ * U * U * q.h};
}

// ---------------------------------------------------------------------------------------------
// Gresho-Chan.

double gresho_v_phi(double r) {
  r = std::abs(r);
  if (r < 0.2) return 5.0 * r;
  if (r < 0.4) return 2.0 - 5.0 * r;
  return 0.0;
}

double gresho_pressure(double r) {
  r = std::abs(r);
  if (r < 0.2) return 5.0 + 12.5 * r * r;
  if (r < 0.4) return 9.0 + 12.5 * r * r - 20.0 * r + 4.0 * std::log(5.0 * r);
  return 3.0 + 4.0 * std::numbers::ln2;
}

Vec2 gresho_velocity(double x, double y) {
  const double r = std::hypot(x, y);
  if (!(r > 0)) return {};
  const double v = gresho_v_phi(r);
  return {-v * y / r, v * x / r};
}

}  // namespace qdstar::analysis
