// qdstar engine: the standard SPH force loops (seed eqs. 3, 4, 7; docs/physics.md section 5, standard
// SPH). The pair factor and the viscosity are the pure functions of sph/sph_pair.hpp.
#pragma once
#include <algorithm>
#include <array>
#include <vector>

#include "core/particles.hpp"
#include "neighbors/kdtree.hpp"
#include "sph/sph_pair.hpp"
#include "sph/vec.hpp"

namespace qdstar::sph {

/// Particle i's state for sph_pair().
template <int D>
inline SphSide<D> sph_side(const Particles<D>& p, std::size_t i) {
  SphSide<D> s;
  for (int k = 0; k < D; ++k) s.v[k] = p.v[k][i];
  s.rho = p.rho[i];
  s.p = p.p[i];
  s.c = p.c[i];
  s.h = p.h[i];
  return s;
}

/// Standard SPH (seed eqs. 3, 4, 7) with the symmetrised kernel gradient. Two passes: accelerations,
/// then du/dt with the time-centred velocities xdot* = v + a dt/2 of both particles, which makes the
/// update conserve total energy to round-off (the pairwise work terms cancel exactly).
/// ext: an external acceleration (self-gravity) added to a, m/s^2.
template <int D>
void sph_force(Particles<D>& p, const Domain<D>& dom, const neighbors::NeighborList& nl, const SphOptions& opt,
               double dt, const std::array<std::vector<double>, D>* ext = nullptr) {
  const std::size_t n = p.size();
#pragma omp parallel for schedule(dynamic, 64)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec<D> xi = p.pos(i);
    const SphSide<D> si = sph_side<D>(p, i);
    Vec<D> acc{};
    double vsig = p.c[i];
    for (std::size_t s = nl.offset[i]; s < nl.offset[i + 1]; ++s) {
      const auto j = nl.index[s];
      const Vec<D> r = dom.separation(xi, p.pos(j));
      const SphPairTerms t = sph_pair<D>(si, sph_side<D>(p, j), r, dot<D>(r, r), opt);
      if (t.gw == 0.0) continue;  // outside both kernels
      for (int k = 0; k < D; ++k) acc[k] -= p.m[j] * t.F * t.gw * r[k];
      vsig = std::max(vsig, p.c[i] + p.c[j] - 3.0 * std::min(0.0, t.w));
    }
    for (int k = 0; k < D; ++k) p.a[k][i] = ext ? acc[k] + (*ext)[k][i] : acc[k];
    p.vsig[i] = vsig;
  }
  auto xdot = [&](std::size_t i, int k) { return p.v[k][i] + (p.fixed[i] ? 0.0 : 0.5 * dt * p.a[k][i]); };
#pragma omp parallel for schedule(dynamic, 64)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec<D> xi = p.pos(i);
    const SphSide<D> si = sph_side<D>(p, i);
    double du = 0;
    for (std::size_t s = nl.offset[i]; s < nl.offset[i + 1]; ++s) {
      const auto j = nl.index[s];
      const Vec<D> r = dom.separation(xi, p.pos(j));
      const SphPairTerms t = sph_pair<D>(si, sph_side<D>(p, j), r, dot<D>(r, r), opt);
      if (t.gw == 0.0) continue;  // outside both kernels
      double vg = 0;
      for (int k = 0; k < D; ++k) vg += (xdot(i, k) - xdot(j, k)) * t.gw * r[k];
      du += 0.5 * p.m[j] * t.F * vg;
    }
    p.du[i] = du;
  }
}

}  // namespace qdstar::sph
