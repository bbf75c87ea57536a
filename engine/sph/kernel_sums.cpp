// qdstar engine: the vectorised inner sums of the density and gradient passes (kernel_sums.hpp).
#include "sph/kernel_sums.hpp"

namespace qdstar::sph::detail {
namespace {

template <class K>
[[gnu::always_inline]] inline void density_sums_k(const double* r2, const double* m, std::size_t n, double h,
                                                  double* in_r2, double* in_m, double& sum, double& dsum) {
  // The neighbours inside the support first, in list order (store every entry, advance past those
  // inside: no branch), so that the vector sum below does not depend on the entries outside it.
  const double cut2 = K::kSupport * K::kSupport * h * h;
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    in_r2[k] = r2[i];
    in_m[k] = m[i];
    k += r2[i] < cut2 ? 1 : 0;
  }
  double s = 0, ds = 0;
#pragma omp simd reduction(+ : s, ds)
  for (std::size_t i = 0; i < k; ++i) {
    double wv, dwh;
    K::w_and_dh_arith(in_r2[i], h, wv, dwh);
    s += in_m[i] * wv;
    ds += in_m[i] * dwh;
  }
  sum = s;
  dsum = ds;
}

template <class K, int D>
[[gnu::always_inline]] inline void gradient_sums_k(const GradientTerms& t, std::size_t n, double h, GradientSums& out) {
  double M[D][D] = {}, gr[D] = {}, gp[D] = {}, gv[D][D] = {};
  const double *r2 = t.r2, *V = t.V, *drho = t.drho, *dp = t.dp;
  const double* r[D];
  const double* dv[D];
  for (int k = 0; k < D; ++k) { r[k] = t.r[k]; dv[k] = t.dv[k]; }
#pragma omp simd reduction(+ : M, gr, gp, gv)
  for (std::size_t s = 0; s < n; ++s) {
    const double f = V[s] * K::dw_over_r_inside(r2[s], h);
    for (int l = 0; l < D; ++l) {
      const double gw = f * r[l][s];
      for (int k = 0; k < D; ++k) M[k][l] -= r[k][s] * gw;
      gr[l] += drho[s] * gw;
      gp[l] += dp[s] * gw;
      for (int k = 0; k < D; ++k) gv[k][l] += dv[k][s] * gw;
    }
  }
  for (int k = 0; k < D; ++k) {
    out.g_rho[k] = gr[k];
    out.g_p[k] = gp[k];
    for (int l = 0; l < D; ++l) { out.M[k][l] = M[k][l]; out.g_v[k][l] = gv[k][l]; }
  }
}

}  // namespace

[[gnu::target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")]]
void separations(const double* const x[3], const double* xi, const double* box, const std::uint32_t* idx,
                 std::size_t n, double* const r[3], double* r2) {
  const double *x0 = x[0], *x1 = x[1], *x2 = x[2];
  double *r0 = r[0], *r1 = r[1], *rz = r[2];
  const double a0 = xi[0], a1 = xi[1], a2 = xi[2], b0 = box[0], b1 = box[1], b2 = box[2];
  const double h0 = 0.5 * b0, h1 = 0.5 * b1, h2 = 0.5 * b2;
  // Domain::separation as selects: an open axis (box 0) has h = 0, and d -/+ 0 is d.
  auto wrap = [](double d, double b, double hb) { return d > hb ? d - b : (d < -hb ? d + b : d); };
#pragma omp simd
  for (std::size_t s = 0; s < n; ++s) {
    const std::uint32_t j = idx[s];
    const double d0 = wrap(a0 - x0[j], b0, h0), d1 = wrap(a1 - x1[j], b1, h1), d2 = wrap(a2 - x2[j], b2, h2);
    r0[s] = d0;
    r1[s] = d1;
    rz[s] = d2;
    r2[s] = d0 * d0 + d1 * d1 + d2 * d2;
  }
}

[[gnu::target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")]]
void gather_columns(const double* const* src, const double* base, int columns, const std::uint32_t* idx,
                    std::size_t n, double* const* dst) {
  for (int c = 0; c < columns; ++c) {
    const double* from = src[c];
    double* to = dst[c];
    const double b = base[c];
#pragma omp simd
    for (std::size_t s = 0; s < n; ++s) to[s] = from[idx[s]] - b;
  }
}

[[gnu::target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")]]
void gradient_sums(KernelFamily family, int dim, const GradientTerms& t, std::size_t n, double h, GradientSums& out) {
  if (family == KernelFamily::kGaussian) {
    switch (dim) {
      case 1: return gradient_sums_k<GaussianKernel<1>, 1>(t, n, h, out);
      case 2: return gradient_sums_k<GaussianKernel<2>, 2>(t, n, h, out);
      default: return gradient_sums_k<GaussianKernel<3>, 3>(t, n, h, out);
    }
  }
  switch (dim) {
    case 1: return gradient_sums_k<WendlandC2Kernel<1>, 1>(t, n, h, out);
    case 2: return gradient_sums_k<WendlandC2Kernel<2>, 2>(t, n, h, out);
    default: return gradient_sums_k<WendlandC2Kernel<3>, 3>(t, n, h, out);
  }
}

[[gnu::target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")]]
void density_sums(KernelFamily family, int dim, const double* r2, const double* m, std::size_t n, double h,
                  double* scratch, double& sum, double& dsum) {
  double *in_r2 = scratch, *in_m = scratch + n;
  if (family == KernelFamily::kGaussian) {
    switch (dim) {
      case 1: return density_sums_k<GaussianKernel<1>>(r2, m, n, h, in_r2, in_m, sum, dsum);
      case 2: return density_sums_k<GaussianKernel<2>>(r2, m, n, h, in_r2, in_m, sum, dsum);
      default: return density_sums_k<GaussianKernel<3>>(r2, m, n, h, in_r2, in_m, sum, dsum);
    }
  }
  switch (dim) {
    case 1: return density_sums_k<WendlandC2Kernel<1>>(r2, m, n, h, in_r2, in_m, sum, dsum);
    case 2: return density_sums_k<WendlandC2Kernel<2>>(r2, m, n, h, in_r2, in_m, sum, dsum);
    default: return density_sums_k<WendlandC2Kernel<3>>(r2, m, n, h, in_r2, in_m, sum, dsum);
  }
}

}  // namespace qdstar::sph::detail
