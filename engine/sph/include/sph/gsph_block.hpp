// qdstar engine: one particle's GSPH pairs as a block (structure of arrays), evaluated by passes that
// the compiler vectorises (gsph_block.cpp, compiled for AVX-512, AVX2+FMA and baseline x86-64 and
// picked at run time): the kernel gradients, the interfaces and the closed-form Riemann solutions for
// all pairs, the iterative solves one by one where a pair needs one, then the rates. Each pass calls
// the pure pair stages of sph/gsph_pair.hpp, so the block computes what gsph_pair() computes, pair by
// pair (to 1 ulp in the Gaussian's kernel, whose vectorised exp is exp_arith). What keeps the passes
// vectorisable with GCC 12: each loop body is one always-inline call (omp simd would keep a body's
// by-reference locals in memory per lane), selects choose between values of the pair, never between
// the constants 0 and 1 (a bool conversion), and integer work (exp_arith) has a loop of its own.
// 3D only (the 1D and 2D loops call gsph_pair() directly).
#pragma once
#include <cstddef>
#include <cstdint>

#include "sph/gsph_pair.hpp"
#include "sph/kernel.hpp"

namespace qdstar::sph::detail {

/// The pairs (i, j) of one particle i, n of them, gathered: the separation and the j sides.
/// Units as GsphSide and gsph_pair(): r = x_i - x_j (m), r2 = |r|^2 (m^2).
struct GsphBlock {
  std::size_t n = 0;
  const double* r[3] = {};
  const double* r2 = nullptr;
  const double* v[3] = {};
  const double *m = nullptr, *rho = nullptr, *p = nullptr, *c = nullptr, *h = nullptr, *gamma = nullptr;
  const double* tillotson = nullptr;  ///< 1 where j's material is a Tillotson EOS, else 0
  const double* grad_rho[3] = {};     ///< read when the options need gradients
  const double* grad_p[3] = {};
  const double* grad_v[3][3] = {};
  double* work = nullptr;  ///< scratch, kWork * n doubles
  /// What each pair adds to particle j: acceleration (m/s^2), S (W/kg), signal speed (m/s, 0 for a
  /// pair outside both kernels).
  double* a_j[3] = {};
  double* s_j = nullptr;
  double* vsig = nullptr;
  static constexpr std::size_t kWork = 16;
};

/// What the block adds to particle i: acceleration (m/s^2), S (W/kg), largest signal speed (m/s).
struct GsphBlockSums {
  double a[3] = {0, 0, 0};
  double s = 0;
  double vsig = 0;
};

void gsph_block(KernelFamily family, const GsphSide<3>& si, const GsphBlock& b, const GsphOptions& opt, double dt,
                GsphBlockSums& out);

}  // namespace qdstar::sph::detail
