// qdstar engine: one particle's standard SPH pairs j > i as a block (structure of arrays), evaluated
// by loops that the compiler vectorises (sph_block.cpp, compiled for AVX-512, AVX2+FMA and baseline
// x86-64 and picked at run time). Each pair is evaluated once, for both particles: its share of
// particle i is summed, its share of particle j is written per pair for the caller to scatter. The
// loop bodies call the pure pair functions of sph/sph_pair.hpp, so the blocks compute what the
// pair-by-pair loop computes, summed in another order (to round-off).
// 3D only (the 1D and 2D loops of sph/sph_force.hpp call sph_pair() directly).
#pragma once
#include <cstddef>

#include "sph/sph_pair.hpp"

namespace qdstar::sph::detail {

/// The pairs (i, j > i) of one particle i, n of them, gathered: the separation and the j sides. The
/// pairs are those inside either kernel (in list order), and may include pairs at the edge whose
/// gradient factor is exactly 0: they add nothing. Units as SphSide and sph_pair(): r = x_i - x_j (m),
/// r2 = |r|^2 (m^2).
struct SphBlock {
  std::size_t n = 0;
  const double* r[3] = {};
  const double* r2 = nullptr;
  const double* v[3] = {};  ///< velocity, m/s
  const double *m = nullptr, *rho = nullptr, *p = nullptr, *c = nullptr, *h = nullptr, *alpha = nullptr;
  const double* xdot[3] = {};  ///< time-centred velocity v + a dt/2 (v for a fixed particle), m/s; work pass only
  const double* u = nullptr;   ///< specific internal energy, J/kg; work pass only
  /// Each pair's share of particle j: acceleration (m/s^2), rho_j div v_j (kg m^-3 s^-1) and signal
  /// speed (m/s, 0 outside both kernels) in the first pass; du_j/dt (J/(kg s)) in the second.
  double* a_j[3] = {};
  double* dv_j = nullptr;
  double* vsig_j = nullptr;
  double* du_j = nullptr;
};

/// What the pairs add to particle i in the first pass: -sum_j m_j F gw r (m/s^2), the largest signal
/// speed c_i + c_j - 3 min(0, w) (m/s; 0 if no pair is inside a kernel), and -sum_j m_j vgw
/// (kg m^-3 s^-1, rho_i div v_i).
struct SphAccelSums {
  double a[3] = {0, 0, 0};
  double vsig = 0;
  double dv = 0;
};

/// The first pass over i's block; m_i in kg.
void sph_block_accel(const SphSide<3>& si, double m_i, const SphBlock& b, const SphOptions& opt, SphAccelSums& out);

/// The second pass: returns particle i's share of du/dt, J/(kg s), sum_j m_j [Fu (xdot*_i - xdot*_j) .
/// gw r + the conductivity] (sph/sph_force.hpp), and writes each pair's share of du_j/dt. gravity
/// selects the conductivity's signal speed (conductivity_signal()).
double sph_block_work(const SphSide<3>& si, double m_i, const Vec<3>& xdot_i, double u_i, const SphBlock& b,
                      const SphOptions& opt, bool gravity);

}  // namespace qdstar::sph::detail
