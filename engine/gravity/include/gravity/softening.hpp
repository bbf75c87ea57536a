// qdstar engine: the softened pair law of self-gravity, as small pure functions.
// The softening is the SPH kernel itself (Price & Monaghan 2007): particle j's mass is spread as the
// truncated, shifted Gaussian W(r, h) of engine/sph/kernel.hpp, so the pull of j is Newtonian with the
// kernel mass enclosed within r, M(<r) = m_j F(r/h), and exactly Newtonian beyond r = 3h. The pair
// uses the mean smoothing length h_ij = (h_i + h_j)/2, which makes the pair force antisymmetric.
// Units: r, h in m; the functions return the dimensionless kernel factors below.
#pragma once
#include <algorithm>
#include <cmath>
#include <numbers>

#include "sph/kernel.hpp"

namespace qdstar::gravity {

/// Support of the softened law in units of h_ij: beyond it the pair is exactly Newtonian.
inline constexpr double kSoftSupport = 3.0;

/// f(q) = (int_0^q e^{-t^2} dt - q e^{-q^2}) / q^3 (series below q = 0.1, where the difference cancels).
inline double cancel_factor(double q) {
  const double q2 = q * q;
  if (q < 0.1) return 2.0 / 3.0 + q2 * (-0.4 + q2 * (1.0 / 7.0 - q2 / 27.0));
  return (0.5 * std::sqrt(std::numbers::pi) * std::erf(q) - q * std::exp(-q2)) / (q2 * q);
}

/// Force factor g(q) with a_i = -G m_j g(q) / h^3 * (x_i - x_j): g = F(q)/q^3, where F(q) is the kernel
/// mass fraction inside q = r/h, F(q) = 4/(sqrt(pi) I) [q^3 f(q)/2 - e^-9 q^3/3] (I: kernel normalisation).
/// g = 1/q^3 for q >= 3 (Newtonian); finite as q -> 0.
inline double force_factor(double q) {
  using K = sph::GaussianKernel<3>;
  if (q >= kSoftSupport) return 1.0 / (q * q * q);
  return 4.0 / (std::sqrt(std::numbers::pi) * K::kInside) * (0.5 * cancel_factor(q) - K::kE9 / 3.0);
}

/// Potential factor p(q) with phi_i = -G m_j p(q) / h: p = 1/q for q >= 3; inside,
/// p = F(q)/q + 4/(sqrt(pi) I) [(e^{-q^2} - e^-9)/2 - e^-9 (9 - q^2)/2] (continuous at q = 3).
inline double potential_factor(double q) {
  using K = sph::GaussianKernel<3>;
  if (q >= kSoftSupport) return 1.0 / q;
  const double c = 4.0 / (std::sqrt(std::numbers::pi) * K::kInside);
  const double q2 = q * q;
  const double F_over_q = c * q2 * (0.5 * cancel_factor(q) - K::kE9 / 3.0);
  return F_over_q + c * (0.5 * (std::exp(-q2) - K::kE9) - 0.5 * K::kE9 * (9.0 - q2));
}

/// The two factors tabulated on q in [0, 3] (erf and exp cost ~30 ns each); linear interpolation on
/// 8192 intervals: relative error below 1e-7 (tests/engine/gravity). The particle loops now use
/// SofteningSeries below (more accurate, and no memory reads in the vectorised loop).
class SofteningTable {
 public:
  static constexpr int kN = 8192;
  static const SofteningTable& get() {
    static const SofteningTable t;  // immutable after construction (thread-safe initialisation)
    return t;
  }
  /// g(q) and p(q) for q < 3.
  void factors(double q, double& g, double& p) const {
    const double s = q * kScale;
    const int i = std::min(static_cast<int>(s), kN - 1);
    const double w = s - i;
    g = g_[i] + w * (g_[i + 1] - g_[i]);
    p = p_[i] + w * (p_[i + 1] - p_[i]);
  }
  /// q -> table position; the tables at nodes 0..kN (for vectorised loops that interpolate themselves).
  static constexpr double kScale = kN / kSoftSupport;
  const double* g_nodes() const { return g_; }
  const double* p_nodes() const { return p_; }

 private:
  SofteningTable() {
    for (int i = 0; i <= kN; ++i) {
      const double q = std::min(i / kScale, kSoftSupport * (1 - 1e-15));
      g_[i] = force_factor(q);
      p_[i] = potential_factor(q);
    }
  }
  double g_[kN + 1], p_[kN + 1];
};

/// The two factors as polynomials in u = q^2 / 4.5 - 1 (q in [0, 3] -> u in [-1, 1]) of degree 14:
/// Chebyshev interpolation of the closed forms, then power form for Horner's rule (the coefficients
/// sum to 0.75 in magnitude, so no cancellation). Relative error below 1e-8 on [0, 3] (tests/engine/
/// gravity), without the table's memory reads, so vectorised loops evaluate it in registers.
class SofteningSeries {
 public:
  static constexpr int kDeg = 14;
  static const SofteningSeries& get() {
    static const SofteningSeries s;  // immutable after construction (thread-safe initialisation)
    return s;
  }
  /// Horner's rule for the polynomial with coefficients c[0..kDeg] (power form) at u.
  static double horner(const double* c, double u) {
    double v = c[kDeg];
    for (int j = kDeg - 1; j >= 0; --j) v = v * u + c[j];
    return v;
  }
  /// g(q) and p(q) for q <= 3, from q^2.
  void factors_q2(double q2, double& g, double& p) const {
    const double u = q2 * (1.0 / 4.5) - 1.0;
    g = horner(ag_, u);
    p = horner(ap_, u);
  }
  const double* g_coefficients() const { return ag_; }
  const double* p_coefficients() const { return ap_; }

 private:
  SofteningSeries() {
    constexpr int N = kDeg;
    double cg[N + 1], cp[N + 1];  // Chebyshev coefficients from the values at the N + 1 Chebyshev nodes
    for (int j = 0; j <= N; ++j) {
      double sg = 0, sp = 0;
      for (int k = 0; k <= N; ++k) {
        const double t = std::numbers::pi * (k + 0.5) / (N + 1), u = std::cos(t);
        const double q = std::min(std::sqrt(std::max(0.0, 4.5 * (u + 1))), kSoftSupport * (1 - 1e-15));
        sg += force_factor(q) * std::cos(j * t);
        sp += potential_factor(q) * std::cos(j * t);
      }
      cg[j] = (j == 0 ? 1.0 : 2.0) / (N + 1) * sg;
      cp[j] = (j == 0 ? 1.0 : 2.0) / (N + 1) * sp;
    }
    // Power form: T_0 = 1, T_1 = u, T_{k+1} = 2 u T_k - T_{k-1}.
    double T[N + 1][N + 1] = {}, next[N + 1];
    T[0][0] = 1;
    T[1][1] = 1;
    for (int k = 1; k < N; ++k) {
      for (int i = 0; i <= N; ++i) next[i] = (i > 0 ? 2 * T[k][i - 1] : 0.0) - T[k - 1][i];
      for (int i = 0; i <= N; ++i) T[k + 1][i] = next[i];
    }
    for (int i = 0; i <= N; ++i) {
      ag_[i] = 0;
      ap_[i] = 0;
      for (int k = 0; k <= N; ++k) {
        ag_[i] += cg[k] * T[k][i];
        ap_[i] += cp[k] * T[k][i];
      }
    }
  }
  double ag_[kDeg + 1], ap_[kDeg + 1];
};

}  // namespace qdstar::gravity
