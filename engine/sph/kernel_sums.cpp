// qdstar engine: the vectorised inner sums of the density pass (kernel_sums.hpp).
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
    K::w_and_dh(in_r2[i], h, wv, dwh);
    s += in_m[i] * wv;
    ds += in_m[i] * dwh;
  }
  sum = s;
  dsum = ds;
}

}  // namespace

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
