// qdstar engine: the inner sums of the density and gradient passes over a particle's gathered
// neighbours, as straight-line loops compiled for AVX-512, AVX2+FMA and baseline x86-64 and picked at
// run time (GCC target_clones; kernel_sums.cpp), so that one binary uses the widest vectors there are.
// The kernels are those of sph/kernel.hpp, named by their family.
#pragma once
#include <cstddef>

#include "sph/kernel.hpp"

namespace qdstar::sph::detail {

/// sum = sum_s m[s] W(r2[s], h) and dsum = sum_s m[s] dW/dh(r2[s], h) over n neighbours; r2 in m^2,
/// m in kg, h in m (seed eq. 1 and its h derivative for the Newton iteration of h). Only the
/// neighbours inside the support are summed, in their order, so that the result does not depend on
/// what else the list holds (a resumed run builds its lists at other steps). scratch: 2 n doubles.
void density_sums(KernelFamily family, int dim, const double* r2, const double* m, std::size_t n, double h,
                  double* scratch, double& sum, double& dsum);

}  // namespace qdstar::sph::detail
