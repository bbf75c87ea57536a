// qdstar engine: the inner sums of the density and gradient passes over a particle's gathered
// neighbours, as straight-line loops compiled for AVX-512, AVX2+FMA and baseline x86-64 and picked at
// run time (GCC target_clones; kernel_sums.cpp), so that one binary uses the widest vectors there are.
// The kernels are those of sph/kernel.hpp, named by their family.
#pragma once
#include <cstddef>
#include <cstdint>

#include "sph/kernel.hpp"

namespace qdstar::sph::detail {

/// One particle's list entries gathered (a 3D loop of gathers, vectorised): for s < n and j = idx[s],
/// r[k][s] = xi[k] - x[k][j] on axis k, the nearest periodic image where box[k] > 0 (the period, m;
/// 0 for an open axis), with the same bits as Domain::separation; r2[s] = |r|^2 (m^2).
void separations(const double* const x[3], const double* xi, const double* box, const std::uint32_t* idx,
                 std::size_t n, double* const r[3], double* r2);

/// Columns of the neighbours' fields (vectorised gathers): dst[c][s] = src[c][idx[s]] - base[c] for
/// c < columns, s < n.
void gather_columns(const double* const* src, const double* base, int columns, const std::uint32_t* idx,
                    std::size_t n, double* const* dst);

/// separations() into the first n entries of r and r2, then the entries with keep(r2, index) moved to
/// the front in order, their indices to out; returns how many. r, r2 and out have room for n entries.
template <class Keep>
std::size_t gather_within(const double* const x[3], const double* xi, const double* box, const std::uint32_t* idx,
                          std::size_t n, double* const r[3], double* r2, std::uint32_t* out, Keep&& keep) {
  separations(x, xi, box, idx, n, r, r2);
  std::size_t m = 0;
  for (std::size_t s = 0; s < n; ++s) {  // store every entry, advance past those kept: no branch
    const double d2 = r2[s];
    for (int k = 0; k < 3; ++k) r[k][m] = r[k][s];
    r2[m] = d2;
    out[m] = idx[s];
    m += keep(d2, idx[s]) ? 1 : 0;
  }
  return m;
}

/// sum = sum_s m[s] W(r2[s], h) and dsum = sum_s m[s] dW/dh(r2[s], h) over n neighbours; r2 in m^2,
/// m in kg, h in m (seed eq. 1 and its h derivative for the Newton iteration of h). Only the
/// neighbours inside the support are summed, in their order, so that the result does not depend on
/// what else the list holds (a resumed run builds its lists at other steps). scratch: 2 n doubles.
void density_sums(KernelFamily family, int dim, const double* r2, const double* m, std::size_t n, double h,
                  double* scratch, double& sum, double& dsum);

/// One particle's neighbours inside its kernel's support, gathered (structure of arrays, n entries):
/// r[l] = x_i - x_j on axis l (m), r2 = |r|^2 (m^2), V = m_j / rho_j (m^3), drho = rho_j - rho_i
/// (kg/m^3), dp = P_j - P_i (Pa), dv[k] = v_k,j - v_k,i (m/s).
struct GradientTerms {
  const double* r[3] = {nullptr, nullptr, nullptr};
  const double* r2 = nullptr;
  const double* V = nullptr;
  const double* drho = nullptr;
  const double* dp = nullptr;
  const double* dv[3] = {nullptr, nullptr, nullptr};
};

/// The sums of the corrected gradients (docs/physics.md section 4.4): with gw_l = V_j (1/r) dW/dr r_l,
/// M[k][l] = -sum r_k gw_l, g_rho[l] = sum drho gw_l, g_p[l] = sum dp gw_l, g_v[k][l] = sum dv_k gw_l.
struct GradientSums {
  double M[3][3] = {}, g_rho[3] = {}, g_p[3] = {}, g_v[3][3] = {};
};

void gradient_sums(KernelFamily family, int dim, const GradientTerms& t, std::size_t n, double h, GradientSums& out);

}  // namespace qdstar::sph::detail
