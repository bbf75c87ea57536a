// qdstar engine: linearly exact (matrix-corrected) SPH gradients of rho, P and v (docs/physics.md
// section 4.4, gradients): the correction's DxD inverse as a small pure function, and the gradient loop.
#pragma once
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/particles.hpp"
#include "neighbors/kdtree.hpp"
#include "sph/kernel_sums.hpp"
#include "sph/vec.hpp"

namespace qdstar::sph {

/// Invert a DxD matrix in place; returns false if it is ill-conditioned.
template <int D>
bool invert(std::array<std::array<double, D>, D>& M) {
  if constexpr (D == 1) {
    if (!(std::abs(M[0][0]) > 1e-3)) return false;
    M[0][0] = 1.0 / M[0][0];
    return true;
  } else if constexpr (D == 2) {
    const double det = M[0][0] * M[1][1] - M[0][1] * M[1][0];
    if (!(std::abs(det) > 1e-3)) return false;
    const double a = M[0][0];
    M[0][0] = M[1][1] / det; M[1][1] = a / det;
    M[0][1] = -M[0][1] / det; M[1][0] = -M[1][0] / det;
    return true;
  } else {
    const auto& m = M;
    const double c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    const double c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    const double c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    const double det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    if (!(std::abs(det) > 1e-3)) return false;
    std::array<std::array<double, 3>, 3> r;
    r[0][0] = c00; r[1][0] = c01; r[2][0] = c02;
    r[0][1] = m[0][2] * m[2][1] - m[0][1] * m[2][2];
    r[1][1] = m[0][0] * m[2][2] - m[0][2] * m[2][0];
    r[2][1] = m[0][1] * m[2][0] - m[0][0] * m[2][1];
    r[0][2] = m[0][1] * m[1][2] - m[0][2] * m[1][1];
    r[1][2] = m[0][2] * m[1][0] - m[0][0] * m[1][2];
    r[2][2] = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) M[a][b] = r[a][b] / det;
    return true;
  }
}

/// (M^-1)^T b, summed in axis order; b itself where the correction is off (M singular).
template <int D>
inline Vec<D> apply_correction(const std::array<std::array<double, D>, D>& Minv, bool corrected, const Vec<D>& b) {
  if (!corrected) return b;
  Vec<D> out{};
  for (int l = 0; l < D; ++l)
    for (int k = 0; k < D; ++k) out[l] += Minv[k][l] * b[k];
  return out;
}

/// Gradients of rho, P and v with the linear-exactness correction: grad q = M^-T sum_j V_j (q_j - q_i)
/// grad W_ij, M = sum_j V_j (x_j - x_i) (x) grad W_ij (falls back to M = I where M is singular). In
/// 3D the neighbours inside the support are gathered, in list order, and summed by the vectorised
/// detail::gradient_sums, so that the result does not depend on the lists' skin; in 1D and 2D (few
/// neighbours) they are summed one by one. mask: where not null, only the particles with
/// mask[i] != 0 (individual time steps).
template <int D, class K>
void gradient_pass(Particles<D>& p, const Domain<D>& dom, const neighbors::NeighborList& nl,
                   const std::uint8_t* mask = nullptr) {
  const std::size_t n = p.size();
  std::vector<double> vol(D == 3 ? n : 0);  // 3D: each particle's volume m / rho, m^3
#pragma omp parallel
  {
    // 3D: the neighbours inside the support, gathered in list order (structure of arrays), for the
    // vectorised sums (sph/kernel_sums.hpp); 4 + 2 D arrays.
    std::vector<double> buf;
    std::vector<std::uint32_t> in;
    if constexpr (D == 3) {
#pragma omp for schedule(static)
      for (std::size_t j = 0; j < n; ++j) vol[j] = p.m[j] / p.rho[j];
    }
#pragma omp for schedule(dynamic, 64)
    for (std::size_t i = 0; i < n; ++i) {
      if (mask != nullptr && mask[i] == 0) continue;
      const Vec<D> xi = p.pos(i);
      const double h = p.h[i];
      std::array<std::array<double, D>, D> M{};
      Vec<D> g_rho{}, g_p{};
      std::array<Vec<D>, D> g_v{};
      if constexpr (D < 3) {
        // Few neighbours: summed in list order, one by one (zero terms outside the support change
        // nothing).
        for (std::size_t s = nl.begin(i); s < nl.end(i); ++s) {
          const auto j = nl.index[s];
          const Vec<D> r = dom.separation(xi, p.pos(j));  // x_i - x_j
          const double f = K::dw_over_r(dot<D>(r, r), h);
          if (f == 0.0) continue;
          const double Vj = p.m[j] / p.rho[j];
          const double drho = p.rho[j] - p.rho[i], dp = p.p[j] - p.p[i];
          for (int l = 0; l < D; ++l) {
            const double gw = Vj * f * r[l];
            for (int k = 0; k < D; ++k) M[k][l] -= r[k] * gw;
            g_rho[l] += drho * gw;
            g_p[l] += dp * gw;
            for (int k = 0; k < D; ++k) g_v[k][l] += (p.v[k][j] - p.v[k][i]) * gw;
          }
        }
      } else {
        const double cut2 = K::kSupport * K::kSupport * h * h;
        const std::size_t cap = nl.count(i);
        if (buf.size() < (4 + 2 * D) * cap) buf.resize((4 + 2 * D) * cap);
        if (in.size() < cap) in.resize(cap);
        double* r[D];
        double* dv[D];
        for (int k = 0; k < D; ++k) { r[k] = buf.data() + k * cap; dv[k] = buf.data() + (D + k) * cap; }
        double *r2 = buf.data() + 2 * D * cap, *V = r2 + cap, *drho = V + cap, *dp = drho + cap;
        const double* x[3] = {p.x[0].data(), p.x[1].data(), p.x[2].data()};
        const std::size_t m = detail::gather_within(x, xi.data(), dom.box.data(), nl.index.get() + nl.begin(i), cap, r, r2,
                                                    in.data(), [cut2](double d2, std::uint32_t) { return d2 < cut2; });
        // V_j = m_j / rho_j (computed once per pass), rho_j - rho_i, P_j - P_i, v_j - v_i.
        const double* src[6] = {vol.data(), p.rho.data(), p.p.data(), p.v[0].data(), p.v[1].data(), p.v[2].data()};
        const double base[6] = {0.0, p.rho[i], p.p[i], p.v[0][i], p.v[1][i], p.v[2][i]};
        double* dst[6] = {V, drho, dp, dv[0], dv[1], dv[2]};
        detail::gather_columns(src, base, 6, in.data(), m, dst);
        detail::GradientTerms t;
        for (int k = 0; k < D; ++k) { t.r[k] = r[k]; t.dv[k] = dv[k]; }
        t.r2 = r2;
        t.V = V;
        t.drho = drho;
        t.dp = dp;
        detail::GradientSums g;
        detail::gradient_sums(K::kFamily, D, t, m, h, g);
        for (int k = 0; k < D; ++k) {
          g_rho[k] = g.g_rho[k];
          g_p[k] = g.g_p[k];
          for (int l = 0; l < D; ++l) { M[k][l] = g.M[k][l]; g_v[k][l] = g.g_v[k][l]; }
        }
      }
      const bool corrected = invert<D>(M);
      const Vec<D> gr = apply_correction<D>(M, corrected, g_rho), gp = apply_correction<D>(M, corrected, g_p);
      for (int l = 0; l < D; ++l) { p.grad_rho[l][i] = gr[l]; p.grad_p[l][i] = gp[l]; }
      for (int k = 0; k < D; ++k) {
        const Vec<D> gv = apply_correction<D>(M, corrected, g_v[k]);
        for (int l = 0; l < D; ++l) p.grad_v[k][l][i] = gv[l];
      }
    }
  }
}

}  // namespace qdstar::sph
