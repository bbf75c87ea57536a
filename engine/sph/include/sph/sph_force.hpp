// qdstar engine: the standard SPH force loops (seed eqs. 3, 4, 7; docs/physics.md section 5, standard
// SPH). The pair factor, the viscosity, the conductivity and the switch are the pure functions of
// sph/sph_pair.hpp.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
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
  s.alpha = p.alpha[i];
  return s;
}

/// Standard SPH (seed eqs. 3, 4, 7) with the symmetrised kernel gradient (docs/physics.md section 5).
/// Passes: (1) accelerations and div v; (2) du/dt with the time-centred velocities xdot* = v + a dt/2
/// of both particles, which makes the update conserve total energy to round-off (the pairwise work
/// terms cancel exactly), plus the artificial conductivity (antisymmetric, so it cancels too);
/// (3) the viscosity switch advances each alpha over dt, after both passes read the same alphas.
/// A step retried with a smaller dt advances alpha once per force pass. ext: an external
/// acceleration (self-gravity) added to a, m/s^2.
template <int D>
void sph_force(Particles<D>& p, const Domain<D>& dom, const neighbors::NeighborList& nl, const SphOptions& opt,
               double dt, const std::array<std::vector<double>, D>* ext = nullptr) {
  const std::size_t n = p.size();
  // Alphas outside [alpha_min, alpha] (a new particle's 0, or changed options) start at the nearest end.
  for (std::size_t i = 0; i < n; ++i) p.alpha[i] = std::clamp(p.alpha[i], opt.alpha_min, opt.alpha);
  std::vector<double> div_v(opt.switched() ? n : 0);
#pragma omp parallel for schedule(dynamic, 64)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec<D> xi = p.pos(i);
    const SphSide<D> si = sph_side<D>(p, i);
    Vec<D> acc{};
    double vsig = p.c[i], dv = 0;
    for (std::size_t s = nl.begin(i); s < nl.end(i); ++s) {
      const auto j = nl.index[s];
      const Vec<D> r = dom.separation(xi, p.pos(j));
      const SphPairTerms t = sph_pair<D>(si, sph_side<D>(p, j), r, dot<D>(r, r), opt);
      if (t.gw == 0.0) continue;  // outside both kernels
      for (int k = 0; k < D; ++k) acc[k] -= p.m[j] * t.F * t.gw * r[k];
      vsig = std::max(vsig, p.c[i] + p.c[j] - 3.0 * std::min(0.0, t.w));
      dv -= p.m[j] * t.vgw;
    }
    for (int k = 0; k < D; ++k) p.a[k][i] = ext ? acc[k] + (*ext)[k][i] : acc[k];
    p.vsig[i] = vsig;
    if (!div_v.empty()) div_v[i] = dv / p.rho[i];
  }
  auto xdot = [&](std::size_t i, int k) { return p.v[k][i] + (p.fixed[i] ? 0.0 : 0.5 * dt * p.a[k][i]); };
  const bool gravity = ext != nullptr;
#pragma omp parallel for schedule(dynamic, 64)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec<D> xi = p.pos(i);
    const SphSide<D> si = sph_side<D>(p, i);
    double du = 0;
    for (std::size_t s = nl.begin(i); s < nl.end(i); ++s) {
      const auto j = nl.index[s];
      const Vec<D> r = dom.separation(xi, p.pos(j));
      const double r2 = dot<D>(r, r);
      const SphPairTerms t = sph_pair<D>(si, sph_side<D>(p, j), r, r2, opt);
      if (t.gw == 0.0) continue;  // outside both kernels
      double vg = 0;
      for (int k = 0; k < D; ++k) vg += (xdot(i, k) - xdot(j, k)) * t.gw * r[k];
      du += p.m[j] * t.Fu * vg;
      if (opt.alpha_u > 0) {
        const double rhobar = 0.5 * (p.rho[i] + p.rho[j]);
        const double vu = conductivity_signal(p.p[i], p.p[j], rhobar, t.w, gravity);
        du += p.m[j] * conductivity(opt.alpha_u, vu, p.u[i], p.u[j], t.gw * std::sqrt(r2), rhobar);
      }
    }
    p.du[i] = du;
  }
  if (!div_v.empty())
    for (std::size_t i = 0; i < n; ++i) p.alpha[i] = switch_alpha(p.alpha[i], div_v[i], p.h[i], p.c[i], dt, opt);
}

}  // namespace qdstar::sph
