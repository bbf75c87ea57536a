// Kernel normalisation, gradients and h-derivatives against quadrature and finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "sph/gsph_kernel.hpp"
#include "sph/kernel.hpp"
#include "sph/kernel_sums.hpp"

namespace qdstar::sph {
namespace {

/// int |x|^p W d^d x by radial quadrature (Simpson on [0, support h]).
template <class K, int D>
double radial_moment(double h, int p) {
  const int n = 20000;
  const double R = K::kSupport * h, dr = R / n;
  double s = 0;
  for (int k = 0; k <= n; ++k) {
    const double r = k * dr;
    const double wgt = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
    const double shell = D == 1 ? 2.0 : D == 2 ? 2 * std::numbers::pi * r : 4 * std::numbers::pi * r * r;
    s += wgt * shell * std::pow(r, p) * K::w(r * r, h);
  }
  return s * dr / 3;
}

/// Integral of W over R^d.
template <class K, int D>
double integral(double h) { return radial_moment<K, D>(h, 0); }

template <class K>
void check_derivatives(double h) {
  for (double q : {0.1, 0.7, 1.3, 1.9, 2.5}) {
    if (q >= K::kSupport) continue;
    const double r = q * h, e = 1e-6 * h;
    const double dwdr = (K::w((r + e) * (r + e), h) - K::w((r - e) * (r - e), h)) / (2 * e);
    EXPECT_NEAR(K::dw_over_r(r * r, h) * r, dwdr, 1e-6 * std::abs(dwdr) + 1e-9) << "q = " << q;
    const double dwdh = (K::w(r * r, h + e) - K::w(r * r, h - e)) / (2 * e);
    EXPECT_NEAR(K::dw_dh(r * r, h), dwdh, 1e-6 * std::abs(dwdh) + 1e-9) << "q = " << q;
  }
}

TEST(Kernel, GaussianNormalised) {
  EXPECT_NEAR((integral<GaussianKernel<1>, 1>(0.3)), 1.0, 1e-10);
  EXPECT_NEAR((integral<GaussianKernel<2>, 2>(0.3)), 1.0, 1e-10);
  EXPECT_NEAR((integral<GaussianKernel<3>, 3>(0.3)), 1.0, 1e-10);
}
TEST(Kernel, GaussianContinuousAtTruncation) {
  const double h = 1.0;
  EXPECT_NEAR(GaussianKernel<3>::w(9.0 * (1 - 1e-12), h), 0.0, 1e-12);
  EXPECT_EQ(GaussianKernel<3>::w(9.0, h), 0.0);
}
// The force kernel's support is kCut H; integrate it with the same radial quadrature.
struct K1 : GaussianForceKernel<1> { static constexpr double kSupport = kCut; };
struct K3 : GaussianForceKernel<3> { static constexpr double kSupport = kCut; };

TEST(Kernel, GaussianForceKernelNormalisedAndC1) {
  EXPECT_NEAR((integral<K1, 1>(0.3)), 1.0, 1e-10);
  EXPECT_NEAR((integral<K3, 3>(0.3)), 1.0, 1e-10);
  const double H = 0.4, r = 1.1 * H, e = 1e-6 * H;
  const double fd = (GaussianForceKernel<2>::w((r + e) * (r + e), H) - GaussianForceKernel<2>::w((r - e) * (r - e), H)) / (2 * e);
  EXPECT_NEAR(GaussianForceKernel<2>::dw_over_r(r * r, H) * r, fd, 1e-6 * std::abs(fd));
  // The gradient vanishes continuously at the cut.
  const double rc = GaussianForceKernel<3>::kCut * H;
  EXPECT_LT(std::abs(GaussianForceKernel<3>::dw_over_r(rc * rc * (1 - 1e-9), H)), 1e-8);
}
TEST(Kernel, GaussianForceKernelConstantsAreTheFormulas) {
  EXPECT_DOUBLE_EQ(GaussianForceKernel<1>::kInvIntegral, GaussianForceKernel<1>::inv_integral());
  EXPECT_DOUBLE_EQ(GaussianForceKernel<2>::kInvIntegral, GaussianForceKernel<2>::inv_integral());
  EXPECT_DOUBLE_EQ(GaussianForceKernel<3>::kInvIntegral, GaussianForceKernel<3>::inv_integral());
  EXPECT_DOUBLE_EQ(GaussianForceKernel<3>::kExpCut, std::exp(-6.25));
}

TEST(Kernel, WendlandNormalised) {
  EXPECT_NEAR((integral<WendlandC2Kernel<1>, 1>(0.3)), 1.0, 1e-10);
  EXPECT_NEAR((integral<WendlandC2Kernel<2>, 2>(0.3)), 1.0, 1e-10);
  EXPECT_NEAR((integral<WendlandC2Kernel<3>, 3>(0.3)), 1.0, 1e-10);
}
/// Per-axis variance (1/d) int r^2 W d^d r, in units of h^2.
template <class K, int D>
double axis_variance(double h) { return radial_moment<K, D>(h, 2) / D / (h * h); }

// The V^2 moments of a GSPH kernel family are those of a Gaussian with the variance of the product
// of two kernels, sigma^2 / 2 (sph/gsph_kernel.hpp): h_V = sqrt(2 sigma^2). For the Gaussian,
// sigma^2 = h^2 / 2 untruncated, so h_V = h (Inutsuka's moments); the cut at 3 h and the shift by
// exp(-9) lower the truncated kernel's h_V, by 0.25% in 2D and 0.45% in 3D.
template <int D>
void check_moment_scale() {
  const double h = 0.37;
  EXPECT_NEAR(WendlandC2GsphKernel<D>::kMomentScale, std::sqrt(2 * axis_variance<WendlandC2Kernel<D>, D>(h)), 1e-9);
  EXPECT_NEAR(GaussianGsphKernel<D>::kMomentScale, std::sqrt(2 * axis_variance<GaussianKernel<D>, D>(h)), 5e-3);
}
TEST(Kernel, GsphMomentScaleIsTheProductVariance) {
  check_moment_scale<1>();
  check_moment_scale<2>();
  check_moment_scale<3>();
}

// The fused W, dW/dh of the density loop equal the separate functions (Wendland: branch-free form).
template <class K>
void check_fused(double h) {
  for (double q : {0.0, 0.3, 1.1, 1.99, 2.0, 2.5, 3.5}) {
    const double r2 = q * q * h * h;
    double wv, dwh;
    K::w_and_dh(r2, h, wv, dwh);
    EXPECT_NEAR(wv, K::w(r2, h), 1e-13 * K::w(0, h)) << "q = " << q;
    EXPECT_NEAR(dwh, K::dw_dh(r2, h), 1e-12 * std::abs(K::dw_dh(0, h))) << "q = " << q;
  }
}
TEST(Kernel, FusedDensityTermsMatch) {
  check_fused<WendlandC2Kernel<1>>(0.4);
  check_fused<WendlandC2Kernel<2>>(0.4);
  check_fused<WendlandC2Kernel<3>>(0.4);
  check_fused<GaussianKernel<3>>(0.4);
}

TEST(Kernel, DerivativesMatchFiniteDifferences) {
  check_derivatives<GaussianKernel<1>>(0.5);
  check_derivatives<GaussianKernel<2>>(0.5);
  check_derivatives<GaussianKernel<3>>(0.5);
  check_derivatives<WendlandC2Kernel<1>>(0.5);
  check_derivatives<WendlandC2Kernel<2>>(0.5);
  check_derivatives<WendlandC2Kernel<3>>(0.5);
}

// exp_arith (the vectorisable exp of the Gaussian density sums) against the C library: within 1 ulp
// on the kernels' range and far beyond it.
TEST(Kernel, ArithmeticExpWithinOneUlp) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> kernel_range(-9.0, 0.0), wide(-700.0, 700.0);
  double worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const double x = i % 2 ? kernel_range(rng) : wide(rng);
    const double e = std::exp(x), ulp = std::nextafter(e, INFINITY) - e;
    worst = std::max(worst, std::abs(exp_arith(x) - e) / ulp);
  }
  EXPECT_LE(worst, 1.0);
  EXPECT_EQ(exp_arith(0.0), 1.0);
}

// The compiled density sums equal the kernel's own terms summed one by one, and entries outside the
// support (the lists' skin) change nothing, not even the rounding.
template <class K, int D>
void check_density_sums() {
  std::mt19937_64 rng(11 + D);
  const double h = 0.7;
  std::uniform_real_distribution<double> r(0.0, 1.2 * K::kSupport * h), mass(0.5, 1.5);
  std::vector<double> r2, m;
  for (int i = 0; i < 203; ++i) {
    const double x = r(rng);
    r2.push_back(x * x);
    m.push_back(mass(rng));
  }
  std::vector<double> scratch(2 * r2.size() + 8);
  double sum, dsum;
  detail::density_sums(K::kFamily, D, r2.data(), m.data(), r2.size(), h, scratch.data(), sum, dsum);
  double ref = 0, dref = 0, scale = 0;
  for (std::size_t i = 0; i < r2.size(); ++i) {
    ref += m[i] * K::w(r2[i], h);
    dref += m[i] * K::dw_dh(r2[i], h);
    scale += m[i] * K::w(0.0, h);
  }
  EXPECT_NEAR(sum, ref, 1e-13 * scale);
  EXPECT_NEAR(dsum, dref, 1e-12 * scale / h);
  // Four more entries beyond the support, anywhere in the list: bit for bit the same sums.
  for (std::size_t at : {std::size_t{0}, std::size_t{17}, std::size_t{100}, r2.size()}) {
    r2.insert(r2.begin() + static_cast<std::ptrdiff_t>(at), 1.01 * K::kSupport * K::kSupport * h * h);
    m.insert(m.begin() + static_cast<std::ptrdiff_t>(at), 1.0);
  }
  scratch.resize(2 * r2.size());
  double sum2, dsum2;
  detail::density_sums(K::kFamily, D, r2.data(), m.data(), r2.size(), h, scratch.data(), sum2, dsum2);
  EXPECT_EQ(sum2, sum);
  EXPECT_EQ(dsum2, dsum);
}

TEST(Kernel, CompiledDensitySumsMatchAndIgnoreTheSkin) {
  check_density_sums<GaussianKernel<1>, 1>();
  check_density_sums<GaussianKernel<3>, 3>();
  check_density_sums<WendlandC2Kernel<2>, 2>();
  check_density_sums<WendlandC2Kernel<3>, 3>();
}

}  // namespace
}  // namespace qdstar::sph
