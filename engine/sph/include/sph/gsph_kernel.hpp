// qdstar engine: the kernel families of Godunov SPH (docs/physics.md section 2, kernels). A family
// names the density kernel, the force kernel of a pair and the width that the V^2 interpolation
// averages over:
//  - Gaussian (Inutsuka 2002): the product W(x - x_i, h) W(x - x_j, h) integrates to W(x_ij, sqrt2 h)
//    exactly, so the force kernel is grad W(x_ij, sqrt2 h) (tapered at 2.5 sqrt2 h, kernel.hpp), and
//    the product, a Gaussian along the pair, has <s^2> = h^2/4.
//  - Wendland C2 (compact, support 2h): no product rule holds, so the pair uses the density kernel's
//    own gradient grad W(x_ij, h) (Cha & Whitworth 2003; Murante et al. 2011), which keeps GSPH's
//    point-interpolation limit equal to standard SPH with the same kernel; the V^2 moments are those
//    of a Gaussian with the product's variance, sigma^2 / 2, sigma^2 the kernel's per-axis variance
//    (8/21 h^2 in 1D, 5/18 h^2 in 2D, 4/15 h^2 in 3D).
#pragma once
#include <numbers>

#include "sph/kernel.hpp"

namespace qdstar::sph {

template <int D>
struct GaussianGsphKernel {
  static constexpr const char* kName = "Gaussian";
  using Density = GaussianKernel<D>;
  /// Support of the force kernel (and so of the neighbour search) in units of h.
  static constexpr double kSupport = GaussianForceKernel<D>::kCut * std::numbers::sqrt2;
  /// (1/r) dW_F/dr of the pair's force kernel at r^2 (m^2) for smoothing length h (m), m^-(d+2).
  static double force_dw_over_r(double r2, double h) {
    return GaussianForceKernel<D>::dw_over_r(r2, std::numbers::sqrt2 * h);
  }
  /// force_dw_over_r for the vectorised passes (no branch, exp_arith; within 1 ulp of it).
  static double force_dw_over_r_arith(double r2, double h) {
    return GaussianForceKernel<D>::dw_over_r_arith(r2, std::numbers::sqrt2 * h);
  }
  /// h_V / h, where the V^2 interpolation averages over a Gaussian with <s^2> = h_V^2 / 4.
  static constexpr double kMomentScale = 1.0;
};

template <int D>
struct WendlandC2GsphKernel {
  static constexpr const char* kName = "Wendland C2";
  using Density = WendlandC2Kernel<D>;
  static constexpr double kSupport = WendlandC2Kernel<D>::kSupport;
  static double force_dw_over_r(double r2, double h) { return WendlandC2Kernel<D>::dw_over_r(r2, h); }
  static double force_dw_over_r_arith(double r2, double h) { return WendlandC2Kernel<D>::dw_over_r(r2, h); }
  /// sqrt(2 sigma^2) / h: h_V^2 / 4 = sigma^2 / 2 (the product of two kernels has half the variance).
  static constexpr double kMomentScale = D == 1   ? 0.87287156094396956  // sqrt(16/21)
                                         : D == 2 ? 0.74535599249992990  // sqrt(5/9)
                                                  : 0.73029674334022148;  // sqrt(8/15)
};

}  // namespace qdstar::sph
