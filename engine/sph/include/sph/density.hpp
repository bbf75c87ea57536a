// qdstar engine: the density and smoothing-length pass (seed eq. 1; docs/physics.md section 3, density
// and smoothing length) and the EOS pass (docs/physics.md section 8, Tillotson EOS). Loops over the
// particles; the kernels are in sph/kernel.hpp.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/particles.hpp"
#include "eos/eos.hpp"
#include "neighbors/kdtree.hpp"
#include "sph/kernel_sums.hpp"
#include "sph/vec.hpp"

namespace qdstar::sph {

/// Solve rho_i and h_i together by Newton iteration on rho_sum(h) = m (eta/h)^d. Fixed particles
/// keep their density. Returns the index of the first particle whose iteration did not reach a
/// relative residual of 1e-6 in 30 steps (its rho and h are then those of the last step), or n.
/// mask: where not null, only the particles with mask[i] != 0 (individual time steps).
template <int D, class K>
std::size_t density_pass(Particles<D>& p, const Domain<D>& dom, const neighbors::NeighborList& nl, double eta,
                         double h_max = std::numeric_limits<double>::infinity(),
                         const std::uint8_t* mask = nullptr) {
  const std::size_t n = p.size();
  std::size_t unconverged = n;
#pragma omp parallel
  {
    std::vector<double> r2s, ms, scratch;
#pragma omp for schedule(dynamic, 64) reduction(min : unconverged)
    for (std::size_t i = 0; i < n; ++i) {
      if (p.fixed[i] || (mask != nullptr && mask[i] == 0)) continue;
      const Vec<D> xi = p.pos(i);
      const std::size_t nn = nl.count(i);
      r2s.resize(nn);
      ms.resize(nn);
      if constexpr (D == 3) {
        if (scratch.size() < 5 * nn) scratch.resize(5 * nn);
        const double* x[3] = {p.x[0].data(), p.x[1].data(), p.x[2].data()};
        double* r[3] = {scratch.data() + 2 * nn, scratch.data() + 3 * nn, scratch.data() + 4 * nn};
        const std::uint32_t* idx = nl.index.get() + nl.begin(i);
        detail::separations(x, xi.data(), dom.box.data(), idx, nn, r, r2s.data());
        const double* m[1] = {p.m.data()};
        double* to[1] = {ms.data()};
        static constexpr double kZero[1] = {0.0};
        detail::gather_columns(m, kZero, 1, idx, nn, to);
      } else {
        for (std::size_t s = 0; s < nn; ++s) {
          const auto j = nl.index[nl.begin(i) + s];
          const Vec<D> d = dom.separation(xi, p.pos(j));
          r2s[s] = dot<D>(d, d);
          ms[s] = p.m[j];
        }
      }
      const double* r2p = r2s.data();
      const double* mp = ms.data();
      double h = p.h[i];
      const double mi = p.m[i];
      double rho = 0, residual = 0;
      for (int it = 0; it < 30; ++it) {
        double sum, dsum;
        if constexpr (D == 3) {
          detail::density_sums(K::kFamily, D, r2p, mp, nn, h, scratch.data(), sum, dsum);  // vectorised
          sum += mi * K::w(0.0, h);
          dsum += mi * K::dw_dh(0.0, h);
        } else {
          // Few neighbours: in order, one by one (zero terms outside the support change nothing).
          sum = mi * K::w(0.0, h);
          dsum = mi * K::dw_dh(0.0, h);
          for (std::size_t s = 0; s < nn; ++s) {
            double wv, dwh;
            K::w_and_dh(r2p[s], h, wv, dwh);
            sum += mp[s] * wv;
            dsum += mp[s] * dwh;
          }
        }
        double eh = eta / h, target = mi;
        for (int k = 0; k < D; ++k) target *= eh;
        const double f = sum - target;
        const double df = dsum + D * target / h;
        rho = sum;
        residual = std::abs(f) / target;
        if (residual < 1e-10) break;
        double hn = h - f / df;
        // rho_sum h^d grows with h, so the root lies below h where f > 0 and above where f < 0; a
        // Newton step the other way (df < 0 where the sum falls steeply) is replaced by a bracket step.
        if (f > 0 && hn > h) hn = 0.8 * h;
        if (f < 0 && hn < h) hn = 1.25 * h;
        if (!(hn > 0.5 * h)) hn = 0.5 * h;  // also catches NaN
        if (hn > 1.5 * h) hn = 1.5 * h;
        // A particle that has left its neighbours (ejecta, vapour) stops at h_max with the density of
        // what is left within reach: it is detached, not unconverged.
        if (hn >= h_max && h >= h_max && f < 0) { residual = 0; break; }
        if (hn > h_max) hn = h_max;
        if (it == 29) break;  // keep h consistent with rho
        h = hn;
      }
      p.rho[i] = rho;
      p.h[i] = h;
      if (!(residual < 1e-6)) unconverged = std::min(unconverged, i);
    }
  }
  return unconverged;
}

/// Pressure, sound speed and effective gamma from the EOS of each particle's material.
template <int D>
void eos_pass(Particles<D>& p, const eos::MaterialTable& mats) {
  const std::size_t n = p.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const eos::Material& mat = mats[p.mat[i]];
    const eos::State st = eos::evaluate(mat, p.rho[i], p.u[i]);
    p.p[i] = st.p;
    p.c[i] = std::sqrt(st.c2);
    p.gamma[i] = mat.kind == eos::Kind::kIdealGas ? mat.ideal.gamma
                                                  : eos::effective_gamma(p.rho[i], st.p, st.c2, 1.0e3);
  }
}

}  // namespace qdstar::sph
