// qdstar engine: SPH kernels as small pure functions of (r^2, h).
//  - Gaussian, truncated at q = r/h = 3 and renormalised (seed eq. 2; Inutsuka 2002): the GSPH kernel.
//  - Wendland C2 (Wendland 1995; Dehnen & Aly 2012) with support 2h: the standard-SPH kernel.
// Units: r, h in m; W in m^-d; grad W in m^-(d+1).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "sph/exp.hpp"
#include "sph/vec.hpp"

namespace qdstar::sph {

/// Which kernel a compiled loop evaluates (sph/kernel_sums.hpp).
enum class KernelFamily : std::uint8_t { kGaussian, kWendlandC2 };

template <int D>
struct GaussianKernel {
  static constexpr KernelFamily kFamily = KernelFamily::kGaussian;
  static constexpr double kSupport = 3.0;  ///< support radius in units of h
  static constexpr double kE9 = 1.2340980408667956e-4;  ///< exp(-9): the shift that makes W continuous at q = 3
  /// Integral over q < 3 of (exp(-q^2) - exp(-9)) in units of pi^(d/2): the normalisation of the
  /// shifted, truncated Gaussian (1D erf 3 - 6 e^-9/sqrt(pi); 2D 1 - 10 e^-9; 3D erf 3 - 42 e^-9/sqrt(pi)).
  static constexpr double kInside = D == 1   ? 0.9995601503471612
                                    : D == 2 ? 0.9987659019591333
                                             : 0.9970535954121197;
  static double norm(double h) {
    const double s = 1.0 / (h * std::sqrt(std::numbers::pi));
    double n = s;
    for (int k = 1; k < D; ++k) n *= s;
    return n / kInside;
  }
  /// W(r, h) = N_d (h sqrt(pi))^-d (exp(-r^2/h^2) - exp(-9)) for r < 3h (seed eq. 2, truncated and
  /// shifted so that W and therefore rho(h) are continuous; the gradient is the Gaussian's).
  static double w(double r2, double h) {
    const double q2 = r2 / (h * h);
    return q2 < kSupport * kSupport ? norm(h) * (std::exp(-q2) - kE9) : 0.0;
  }
  /// (1/r) dW/dr, so that grad W = r_vec * dw_over_r.
  static double dw_over_r(double r2, double h) {
    const double q2 = r2 / (h * h);
    return q2 < kSupport * kSupport ? -2.0 / (h * h) * norm(h) * std::exp(-q2) : 0.0;
  }
  /// dw_over_r for r2 inside the support (not tested), with exp_arith: for the vectorised loops.
  static double dw_over_r_inside(double r2, double h) {
    return -2.0 / (h * h) * norm(h) * exp_arith(-r2 / (h * h));
  }
  /// W and dW/dh at fixed r with one exponential: dW/dh = -d W/h + 2 q^2/h N exp(-q^2).
  static void w_and_dh(double r2, double h, double& wv, double& dwh) {
    const double q2 = r2 / (h * h);
    if (q2 >= kSupport * kSupport) { wv = 0; dwh = 0; return; }
    const double g = norm(h) * std::exp(-q2);
    wv = g - norm(h) * kE9;
    dwh = (-D * wv + 2.0 * q2 * g) / h;
  }
  /// w_and_dh without a branch (both are multiplied by 0 outside the support) and with exp_arith
  /// (within 1 ulp of std::exp), for the vectorised sums (sph/kernel_sums.cpp). The scalar functions
  /// keep std::exp, which is faster where a loop does not vectorise.
  static void w_and_dh_arith(double r2, double h, double& wv, double& dwh) {
    const double q2 = r2 / (h * h), n = norm(h);
    const double inside = q2 < kSupport * kSupport ? 1.0 : 0.0;
    const double g = n * exp_arith(-min_v(q2, kSupport * kSupport));
    wv = inside * (g - n * kE9);
    dwh = inside * (-D * wv + 2.0 * q2 * g) / h;
  }
  static double dw_dh(double r2, double h) { double a, b; w_and_dh(r2, h, a, b); return b; }
};

/// The GSPH force kernel: grad W(x, H) with H = sqrt2 h (docs/physics.md section 2, kernels), a Gaussian
/// cut at q = r/H = 2.5 with a C1 taper, f(q) = exp(-q^2) - exp(-qc^2) (1 + qc^2 - q^2), so that the
/// force goes to zero smoothly at r = 2.5 sqrt2 h = 3.54 h (a plain cut at 3 sqrt2 h would need
/// 2.2 times as many neighbours in 3D for a 0.2% tail). Normalised so that W integrates to 1.
template <int D>
struct GaussianForceKernel {
  static constexpr double kCut = 2.5;  ///< in units of H
  static constexpr double kExpCut = 0.0019304541362277093;  ///< exp(-kCut^2)
  /// 1 / integral of f over all space in units of H^d: inv_integral() rounded (a test holds them equal).
  static constexpr double kInvIntegral = D == 1   ? 0.5807664725988485
                                         : D == 2 ? 0.33566369053790857
                                                  : 0.1963278561089541;
  static double inv_integral() {
    static const double value = [] {
      const double qc = kCut, e = std::exp(-qc * qc), pi = std::numbers::pi;
      double I;
      if constexpr (D == 1) I = std::sqrt(pi) * std::erf(qc) - e * (2 * qc * (1 + qc * qc) - 2 * qc * qc * qc / 3);
      else if constexpr (D == 2) I = pi * (1 - e) - e * 2 * pi * ((1 + qc * qc) * qc * qc / 2 - qc * qc * qc * qc / 4);
      else I = std::pow(pi, 1.5) * std::erf(qc) - 2 * pi * qc * e -
               e * 4 * pi * ((1 + qc * qc) * qc * qc * qc / 3 - std::pow(qc, 5) / 5);
      return 1.0 / I;
    }();
    return value;
  }
  /// (1/r) dW/dr.
  static double dw_over_r(double r2, double H) {
    const double q2 = r2 / (H * H);
    if (q2 >= kCut * kCut) return 0.0;
    double hd = H * H;
    for (int k = 0; k < D; ++k) hd *= H;
    return -2.0 * (std::exp(-q2) - kExpCut) * kInvIntegral / hd;
  }
  /// dw_over_r without a branch and with exp_arith (within 1 ulp of std::exp): for the vectorised
  /// pair passes (sph/gsph_block.cpp).
  static double dw_over_r_arith(double r2, double H) {
    const double q2 = r2 / (H * H);
    double hd = H * H;
    for (int k = 0; k < D; ++k) hd *= H;
    const double g = -2.0 * (exp_arith(-min_v(q2, kCut * kCut)) - kExpCut) * kInvIntegral / hd;
    return q2 < kCut * kCut ? g : 0.0;
  }
  static double w(double r2, double H) {
    const double q2 = r2 / (H * H), qc2 = kCut * kCut;
    if (q2 >= qc2) return 0.0;
    double hd = 1;
    for (int k = 0; k < D; ++k) hd *= H;
    return (std::exp(-q2) - std::exp(-qc2) * (1 + qc2 - q2)) * inv_integral() / hd;
  }
};

template <int D>
struct WendlandC2Kernel {
  static constexpr KernelFamily kFamily = KernelFamily::kWendlandC2;
  static constexpr double kSupport = 2.0;  ///< support radius in units of h
  /// sigma_d for W = sigma_d / h^d f(q), q = r/h < 2.
  static constexpr double kSigma = D == 1 ? 5.0 / 8.0
                                   : D == 2 ? 7.0 / (4.0 * std::numbers::pi)
                                            : 21.0 / (16.0 * std::numbers::pi);
  static double hd(double h) { double r = h; for (int k = 1; k < D; ++k) r *= h; return r; }
  // With t = 1 - q/2: 1D f = t^3 (1 + 1.5 q); 2D, 3D f = t^4 (1 + 2 q).
  static double w(double r2, double h) {
    const double q = std::sqrt(r2) / h;
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    const double f = D == 1 ? t * t * t * (1.0 + 1.5 * q) : t * t * t * t * (1.0 + 2.0 * q);
    return kSigma / hd(h) * f;
  }
  static double dw_over_r(double r2, double h) {
    const double q = std::sqrt(r2) / h;
    const double t = max_v(0.0, 1.0 - 0.5 * q);  // 0 outside the support: no branch
    // (1/q) df/dq: 1D -3 t^2; 2D, 3D -5 t^3 (finite at q = 0).
    const double g = D == 1 ? -3.0 * t * t : -5.0 * t * t * t;
    return kSigma / hd(h) * g / (h * h);
  }
  /// dw_over_r for r2 inside the support (not tested): for the vectorised loops.
  static double dw_over_r_inside(double r2, double h) {
    const double t = 1.0 - 0.5 * std::sqrt(r2) / h;
    const double g = D == 1 ? -3.0 * t * t : -5.0 * t * t * t;
    return kSigma / hd(h) * g / (h * h);
  }
  static double dw_dh(double r2, double h) {
    // W = sigma h^-d f(r/h): dW/dh = -(d W + r dW/dr)/h.
    return -(D * w(r2, h) + r2 * dw_over_r(r2, h)) / h;
  }
  /// W and dW/dh = -(d W + q dW/dq)/h with one square root and no branch (t = 0 outside the
  /// support makes both vanish), so that the density loop vectorises.
  static void w_and_dh(double r2, double h, double& wv, double& dwh) {
    const double ih = 1.0 / h, q = std::sqrt(r2) * ih;
    const double t = max_v(0.0, 1.0 - 0.5 * q), t2 = t * t;
    const double s = kSigma / hd(h);
    if constexpr (D == 1) {
      wv = s * t2 * t * (1.0 + 1.5 * q);
      dwh = -(D * wv - 3.0 * s * q * q * t2) * ih;  // q df/dq = -3 q^2 t^2
    } else {
      wv = s * t2 * t2 * (1.0 + 2.0 * q);
      dwh = -(D * wv - 5.0 * s * q * q * t2 * t) * ih;  // q df/dq = -5 q^2 t^3
    }
  }
  /// The same (already branch-free): the name the vectorised sums call for every family.
  static void w_and_dh_arith(double r2, double h, double& wv, double& dwh) { w_and_dh(r2, h, wv, dwh); }
};

}  // namespace qdstar::sph
