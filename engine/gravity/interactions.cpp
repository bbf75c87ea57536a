// qdstar engine: the vectorised interaction loops of the gravity walk (interactions.hpp). Each loop
// body is straight-line code (selects, no branches), so the compiler vectorises it over the list;
// target_clones picks AVX-512, AVX2+FMA or baseline code at run time.
#include "gravity/interactions.hpp"

#include <algorithm>
#include <cmath>

#include "gravity/softening.hpp"

namespace qdstar::gravity::detail {

#define QDSTAR_GRAVITY_CLONES [[gnu::target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")]]

QDSTAR_GRAVITY_CLONES
void add_cells(const CellList& c, Targets& t) {
  const std::size_t n = c.size();
  const double *cx = c.x.data(), *cy = c.y.data(), *cz = c.z.data(), *cm = c.m.data();
  const double *qxx = c.qxx.data(), *qyy = c.qyy.data(), *qzz = c.qzz.data();
  const double *qxy = c.qxy.data(), *qxz = c.qxz.data(), *qyz = c.qyz.data();
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double xi = t.x[i], yi = t.y[i], zi = t.z[i];
    double ax = 0, ay = 0, az = 0, ph = 0;
#pragma omp simd reduction(+ : ax, ay, az, ph)
    for (std::size_t j = 0; j < n; ++j) {
      const double dx = xi - cx[j], dy = yi - cy[j], dz = zi - cz[j];
      const double ir2 = 1.0 / (dx * dx + dy * dy + dz * dz), ir = std::sqrt(ir2);
      const double ir3 = ir * ir2, ir5 = ir3 * ir2, ir7 = ir5 * ir2;
      const double qx = qxx[j] * dx + qxy[j] * dy + qxz[j] * dz;
      const double qy = qxy[j] * dx + qyy[j] * dy + qyz[j] * dz;
      const double qz = qxz[j] * dx + qyz[j] * dy + qzz[j] * dz;
      const double dqd = dx * qx + dy * qy + dz * qz;
      const double radial = -cm[j] * ir3 - 2.5 * dqd * ir7;
      ax += radial * dx + qx * ir5;
      ay += radial * dy + qy * ir5;
      az += radial * dz + qz * ir5;
      ph -= cm[j] * ir + 0.5 * dqd * ir5;
    }
    t.ax[i] += ax;
    t.ay[i] += ay;
    t.az[i] += az;
    t.phi[i] += ph;
  }
}

QDSTAR_GRAVITY_CLONES
void add_points(const PartList& p, Targets& t) {
  const std::size_t n = p.size();
  const double *px = p.x.data(), *py = p.y.data(), *pz = p.z.data(), *pm = p.m.data();
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double xi = t.x[i], yi = t.y[i], zi = t.z[i];
    double ax = 0, ay = 0, az = 0, ph = 0;
#pragma omp simd reduction(+ : ax, ay, az, ph)
    for (std::size_t j = 0; j < n; ++j) {
      const double dx = xi - px[j], dy = yi - py[j], dz = zi - pz[j];
      const double ir = 1.0 / std::sqrt(dx * dx + dy * dy + dz * dz);
      const double mir = pm[j] * ir, mir3 = mir * ir * ir;
      ax -= mir3 * dx;
      ay -= mir3 * dy;
      az -= mir3 * dz;
      ph -= mir;
    }
    t.ax[i] += ax;
    t.ay[i] += ay;
    t.az[i] += az;
    t.phi[i] += ph;
  }
}

namespace {

/// Softened pull of particles [j0, j1) on one target (sums divided by G). One form for both ranges:
/// with h_e = max(h_ij, r/3), q = r/h_e is 3 beyond the softening, where g(3) = 1/27 and p(3) = 1/3
/// give the Newtonian 1/r^3 and 1/r.
[[gnu::always_inline]] inline void particle_sums(const PartList& p, std::size_t j0, std::size_t j1, const double* cg,
                                                 const double* cp, double xi, double yi, double zi, double hi,
                                                 double& ax, double& ay, double& az, double& ph) {
  const double *px = p.x.data(), *py = p.y.data(), *pz = p.z.data(), *pm = p.m.data(), *phs = p.h.data();
  constexpr int kDeg = SofteningSeries::kDeg;
#pragma omp simd reduction(+ : ax, ay, az, ph)
  for (std::size_t j = j0; j < j1; ++j) {
    const double dx = xi - px[j], dy = yi - py[j], dz = zi - pz[j];
    const double r2 = dx * dx + dy * dy + dz * dz, r = std::sqrt(r2);
    const double hij = 0.5 * (hi + phs[j]), he = std::max(hij, r * (1.0 / kSoftSupport));
    const double ih = 1.0 / he;
    const double u = r2 * ih * ih * (1.0 / 4.5) - 1.0;  // q^2 / 4.5 - 1 in [-1, 1]
    // Horner's rule for both polynomials (softening.hpp), unrolled.
    double gq = cg[kDeg], pq = cp[kDeg];
    for (int k = kDeg - 1; k >= 0; --k) {
      gq = gq * u + cg[k];
      pq = pq * u + cp[k];
    }
    // Beyond the support (h_e = r/3), the exact Newtonian values g(3) = 1/27, p(3) = 1/3.
    const bool newtonian = r >= kSoftSupport * hij;  // as in the direct sum (tree.cpp)
    const double mg = pm[j] * (newtonian ? 1.0 / 27 : gq) * ih * ih * ih;
    const double mp = pm[j] * (newtonian ? 1.0 / 3 : pq) * ih;
    ax -= mg * dx;
    ay -= mg * dy;
    az -= mg * dz;
    ph -= mp;
  }
}

}  // namespace

QDSTAR_GRAVITY_CLONES
void add_particles(const PartList& p, Targets& t) {
  const SofteningSeries& ser = SofteningSeries::get();
  const double *cg = ser.g_coefficients(), *cp = ser.p_coefficients();
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double xi = t.x[i], yi = t.y[i], zi = t.z[i], hi = t.h[i];
    // The target's own source (if in the list) is left out by splitting the loop around it.
    const std::size_t own = t.skip[i] >= 0 ? static_cast<std::size_t>(t.skip[i]) : n;
    double ax = 0, ay = 0, az = 0, ph = 0;
    particle_sums(p, 0, own, cg, cp, xi, yi, zi, hi, ax, ay, az, ph);
    if (own < n) particle_sums(p, own + 1, n, cg, cp, xi, yi, zi, hi, ax, ay, az, ph);
    t.ax[i] += ax;
    t.ay[i] += ay;
    t.az[i] += az;
    t.phi[i] += ph;
  }
}

#undef QDSTAR_GRAVITY_CLONES

}  // namespace qdstar::gravity::detail
