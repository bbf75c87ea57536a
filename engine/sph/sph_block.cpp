// qdstar engine: the vectorised loops over one particle's standard SPH pairs (sph_block.hpp).
#include "sph/sph_block.hpp"

#include <algorithm>
#include <cmath>

namespace qdstar::sph::detail {
namespace {

/// Pair s's j side from the block's columns, as sph_side() gathers it.
[[gnu::always_inline]] inline SphSide<3> side_of(const SphBlock& b, std::size_t s) {
  SphSide<3> j;
  for (int k = 0; k < 3; ++k) j.v[k] = b.v[k][s];
  j.rho = b.rho[s];
  j.p = b.p[s];
  j.c = b.c[s];
  j.h = b.h[s];
  j.alpha = b.alpha[s];
  return j;
}

/// One pair of the first pass: its shares of a_i and rho_i div v_i, its signal speed (0 for a pair
/// outside both kernels, which the pair-by-pair loop skips); j's shares are written to the block.
struct AccelTerms {
  double a[3], dv, vsig;
};
[[gnu::always_inline]] inline AccelTerms accel_pair(const SphSide<3>& si, double mi, const SphBlock& b, std::size_t s,
                                                    const SphOptions& opt) {
  const SphSide<3> sj = side_of(b, s);
  const Vec<3> r{b.r[0][s], b.r[1][s], b.r[2][s]};
  const double r2 = b.r2[s];
  const SphPairTerms t = sph_pair_terms<3>(si, sj, r, r2, sph_pair_gw<3>(r2, si.h, sj.h), opt);
  AccelTerms o;
  const double f = t.F * t.gw;  // symmetric in i, j; r_ji = -r
  o.a[0] = -b.m[s] * f * r[0];
  o.a[1] = -b.m[s] * f * r[1];
  o.a[2] = -b.m[s] * f * r[2];
  b.a_j[0][s] = mi * f * r[0];
  b.a_j[1][s] = mi * f * r[1];
  b.a_j[2][s] = mi * f * r[2];
  o.dv = -b.m[s] * t.vgw;  // vgw is symmetric too
  b.dv_j[s] = -mi * t.vgw;
  const double vs = si.c + sj.c - 3.0 * std::min(0.0, t.w);
  o.vsig = t.gw != 0.0 ? vs : 0.0;
  b.vsig_j[s] = o.vsig;
  return o;
}

/// One pair of the second pass: its share of du_i (the pressure work and the conductivity); j's share
/// is written to the block. (xdot*_j - xdot*_i) . gw r_ji equals (xdot*_i - xdot*_j) . gw r_ij, and the
/// conductivity is antisymmetric (conductivity()).
template <bool Conduct, bool Gravity>
[[gnu::always_inline]] inline double work_pair(const SphSide<3>& si, double mi, double x0, double x1, double x2,
                                               double ui, const SphBlock& b, std::size_t s, const SphOptions& opt) {
  const SphSide<3> sj = side_of(b, s);
  const Vec<3> r{b.r[0][s], b.r[1][s], b.r[2][s]};
  const double r2 = b.r2[s];
  const SphPairTerms t = sph_pair_terms<3>(si, sj, r, r2, sph_pair_gw<3>(r2, si.h, sj.h), opt);
  const double vg = (x0 - b.xdot[0][s]) * t.gw * r[0] + (x1 - b.xdot[1][s]) * t.gw * r[1] +
                    (x2 - b.xdot[2][s]) * t.gw * r[2];
  double du = b.m[s] * t.Fu * vg, du_j = mi * t.Fu_j * vg;
  if constexpr (Conduct) {
    const double rhobar = 0.5 * (si.rho + sj.rho);
    const double vu = conductivity_signal(si.p, sj.p, rhobar, t.w, Gravity);
    const double q = conductivity(opt.alpha_u, vu, ui, b.u[s], t.gw * std::sqrt(r2), rhobar);
    du += b.m[s] * q;
    du_j -= mi * q;
  }
  b.du_j[s] = du_j;
  return du;
}

/// The second pass's loop. Symmetric (opt.symmetric_work) and Gravity are constants here: with them as
/// run-time flags GCC 12 left the loop scalar ("relevant stmt not supported" for the select on the
/// flag); tests/vectorised/check_vectorised.py guards it.
template <bool Conduct, bool Symmetric, bool Gravity>
[[gnu::always_inline]] inline double work(const SphSide<3>& si, double mi, const Vec<3>& xdot_i, double u_i,
                                          const SphBlock& b, const SphOptions& options) {
  SphOptions opt = options;  // a local copy: no store of the loop changes it
  opt.symmetric_work = Symmetric;
  const double x0 = xdot_i[0], x1 = xdot_i[1], x2 = xdot_i[2];
  const std::size_t n = b.n;
  double du = 0;
#pragma omp simd reduction(+ : du)
  for (std::size_t s = 0; s < n; ++s) du += work_pair<Conduct, Gravity>(si, mi, x0, x1, x2, u_i, b, s, opt);
  return du;
}

}  // namespace

[[gnu::target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")]]
void sph_block_accel(const SphSide<3>& side, double mi, const SphBlock& b, const SphOptions& options,
                     SphAccelSums& out) {
  const SphSide<3> si = side;
  const SphOptions opt = options;
  const std::size_t n = b.n;
  double ax = 0, ay = 0, az = 0, dv = 0, vmax = 0;
#pragma omp simd reduction(+ : ax, ay, az, dv) reduction(max : vmax)
  for (std::size_t s = 0; s < n; ++s) {
    const AccelTerms t = accel_pair(si, mi, b, s, opt);
    ax += t.a[0];
    ay += t.a[1];
    az += t.a[2];
    dv += t.dv;
    vmax = std::max(vmax, t.vsig);
  }
  out.a[0] = ax;
  out.a[1] = ay;
  out.a[2] = az;
  out.dv = dv;
  out.vsig = vmax;
}

[[gnu::target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")]]
double sph_block_work(const SphSide<3>& side, double mi, const Vec<3>& xdot_i, double u_i, const SphBlock& b,
                      const SphOptions& opt, bool gravity) {
  const SphSide<3> si = side;
  if (!(opt.alpha_u > 0))  // no conductivity: its signal speed (gravity's choice) is not read
    return opt.symmetric_work ? work<false, true, false>(si, mi, xdot_i, u_i, b, opt)
                              : work<false, false, false>(si, mi, xdot_i, u_i, b, opt);
  if (gravity)
    return opt.symmetric_work ? work<true, true, true>(si, mi, xdot_i, u_i, b, opt)
                              : work<true, false, true>(si, mi, xdot_i, u_i, b, opt);
  return opt.symmetric_work ? work<true, true, false>(si, mi, xdot_i, u_i, b, opt)
                            : work<true, false, false>(si, mi, xdot_i, u_i, b, opt);
}

}  // namespace qdstar::sph::detail
