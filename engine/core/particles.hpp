// qdstar engine: structure-of-arrays particle store, dimension-generic (D = 1, 2, 3).
// Every field is named once here, with its unit. Vectors are stored as D separate arrays.
#pragma once
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace qdstar {

template <int D>
using Vec = std::array<double, D>;

template <int D>
struct Particles {
  using VecField = std::array<std::vector<double>, D>;

  VecField x;                      ///< position, m
  VecField v;                      ///< velocity, m/s
  VecField a;                      ///< acceleration, m/s^2
  std::vector<double> m;           ///< mass, kg
  std::vector<double> rho;         ///< density, kg/m^3
  std::vector<double> u;           ///< specific internal energy, J/kg
  std::vector<double> du;          ///< du/dt, J/(kg s)
  std::vector<double> p;           ///< pressure, Pa
  std::vector<double> c;           ///< sound speed, m/s
  std::vector<double> h;           ///< smoothing length, m
  std::vector<double> vsig;        ///< maximum signal speed over the neighbours (last force pass), m/s
  std::vector<double> gamma;       ///< effective adiabatic index rho c^2 / P (seed eq. 10), dimensionless
  VecField grad_rho;               ///< density gradient, kg/m^4 (second order / cubic V^2)
  VecField grad_p;                 ///< pressure gradient, Pa/m
  std::array<VecField, D> grad_v;  ///< grad_v[k][l] = d v_k / d x_l, 1/s
  std::vector<std::uint64_t> id;   ///< particle id
  std::vector<std::uint16_t> mat;  ///< material id (index into the run's MaterialTable)
  std::vector<std::uint8_t> fixed; ///< 1 = boundary particle: state frozen, moves ballistically

  std::size_t size() const { return m.size(); }

  void resize(std::size_t n) {
    for (int k = 0; k < D; ++k) {
      x[k].resize(n); v[k].resize(n); a[k].resize(n);
      grad_rho[k].resize(n); grad_p[k].resize(n);
      for (int l = 0; l < D; ++l) grad_v[k][l].resize(n);
    }
    for (auto* f : {&m, &rho, &u, &du, &p, &c, &h, &vsig, &gamma}) f->resize(n);
    id.resize(n); mat.resize(n); fixed.resize(n);
  }

  /// Release the spare capacity left by push() (memory per particle matters at 1e6 particles).
  void shrink_to_fit() {
    for (int k = 0; k < D; ++k) {
      x[k].shrink_to_fit(); v[k].shrink_to_fit(); a[k].shrink_to_fit();
      grad_rho[k].shrink_to_fit(); grad_p[k].shrink_to_fit();
      for (int l = 0; l < D; ++l) grad_v[k][l].shrink_to_fit();
    }
    for (auto* f : {&m, &rho, &u, &du, &p, &c, &h, &vsig, &gamma}) f->shrink_to_fit();
    id.shrink_to_fit(); mat.shrink_to_fit(); fixed.shrink_to_fit();
  }

  Vec<D> pos(std::size_t i) const { Vec<D> r; for (int k = 0; k < D; ++k) r[k] = x[k][i]; return r; }
  Vec<D> vel(std::size_t i) const { Vec<D> r; for (int k = 0; k < D; ++k) r[k] = v[k][i]; return r; }

  /// Append one particle; other fields zero.
  std::size_t push(const Vec<D>& pos_, const Vec<D>& vel_, double mass, double rho_, double u_,
                   double h_, std::uint16_t material, bool is_fixed = false) {
    const std::size_t i = size();
    resize(i + 1);
    for (int k = 0; k < D; ++k) { x[k][i] = pos_[k]; v[k][i] = vel_[k]; }
    m[i] = mass; rho[i] = rho_; u[i] = u_; h[i] = h_; mat[i] = material;
    fixed[i] = is_fixed ? 1 : 0; id[i] = i;
    return i;
  }
};

/// Periodic or open domain. For each axis, box[k] > 0 means periodic with that length, starting at lo[k].
template <int D>
struct Domain {
  Vec<D> lo{};   ///< lower corner of periodic axes, m
  Vec<D> box{};  ///< period per axis, m (0 = open)

  /// Minimum-image separation a - b.
  Vec<D> separation(const Vec<D>& a, const Vec<D>& b) const {
    Vec<D> d;
    for (int k = 0; k < D; ++k) {
      d[k] = a[k] - b[k];
      if (box[k] > 0) {
        if (d[k] > 0.5 * box[k]) d[k] -= box[k];
        else if (d[k] < -0.5 * box[k]) d[k] += box[k];
      }
    }
    return d;
  }
  /// Wrap a position into the periodic box.
  double wrap(int k, double xk) const {
    if (box[k] <= 0) return xk;
    double y = xk - lo[k];
    y -= box[k] * std::floor(y / box[k]);
    return lo[k] + (y >= box[k] ? 0.0 : y);
  }
};

}  // namespace qdstar
