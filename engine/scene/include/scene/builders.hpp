// qdstar engine: initial conditions for the test scenes (docs/physics.md section 9, boundaries and scenes).
// Each builder returns particles, the domain (periodic axes) and the materials; no physics is computed here.
#pragma once
#include <algorithm>
#include <cmath>
#include <string>
#include <variant>
#include <vector>

#include "core/error.hpp"
#include "core/particles.hpp"
#include "eos/eos.hpp"
#include "riemann/riemann.hpp"
#include "scene/hydro_options.hpp"
#include "scene/scene.hpp"

namespace qdstar::scene {

template <int D>
struct Setup {
  Particles<D> particles;
  Domain<D> domain;
  eos::MaterialTable materials;
  std::vector<std::string> notes;  ///< what the builder chose, in words
};

/// Smoothing-length factor h = eta (m/rho)^(1/d) of the scheme in d dimensions (sph/scheme.hpp).
inline double default_eta(const Solver& s, int d) {
  return std::visit([d](auto t) { return decltype(t)::default_eta(d); }, hydro_scheme(s));
}

/// Support radius of the neighbour search in units of h (sph/scheme.hpp): 2.5 sqrt2 for GSPH's
/// Gaussian force kernel, 2 for the Wendland C2 kernel.
inline double force_support(const Solver& s) {
  return std::visit([](auto t) { return decltype(t)::kForceSupport; }, hydro_scheme(s));
}

template <int D>
void lattice(const Vec<D>& lo, const std::array<int, D>& n, const Vec<D>& d, auto&& emit) {
  std::array<int, D> idx{};
  while (true) {
    Vec<D> x;
    for (int k = 0; k < D; ++k) x[k] = lo[k] + (idx[k] + 0.5) * d[k];
    emit(x);
    int k = 0;
    while (k < D && ++idx[k] == n[k]) { idx[k] = 0; ++k; }
    if (k == D) break;
  }
}

/// Ideal gas u from P, or the material's u; returns the specific internal energy, J/kg.
inline double tube_energy(const TubeState& s, const ShockTube& t) {
  if (s.internal_energy) return *s.internal_energy;
  return *s.pressure / ((t.gamma - 1.0) * s.density);
}

/// Fastest speed, relative to each side's own fluid, at which a wave from the interface runs into
/// that side (left, right), m/s. Ideal gas: from the exact Riemann solution (shock speed or
/// rarefaction head). Material tube: a generous acoustic bound c + 2 (|dv| + |dp| / (rho c)).
struct WaveReach { double left = 0, right = 0; };
inline WaveReach tube_wave_reach(const ShockTube& t, const eos::Material& mat) {
  auto state = [&](const TubeState& s) {
    const double u = tube_energy(s, t);
    const eos::State e = eos::evaluate(mat, s.density, u);
    return riemann::State{s.density, s.velocity, e.p, std::sqrt(e.c2)};
  };
  const riemann::State L = state(t.left), R = state(t.right);
  WaveReach w;
  if (mat.kind == eos::Kind::kIdealGas) {
    const double g = t.gamma;
    const riemann::Star st = riemann::exact_ideal(L, R, g);
    auto rel = [&](const riemann::State& k) {
      if (st.p <= k.p) return k.c;  // rarefaction head
      return k.c * std::sqrt((g + 1) / (2 * g) * st.p / k.p + (g - 1) / (2 * g));
    };
    w.left = rel(L);
    w.right = rel(R);
  } else {
    const double dv = std::abs(L.u - R.u), dp = std::abs(L.p - R.p);
    w.left = L.c + 2 * (dv + dp / (L.rho * L.c));
    w.right = R.c + 2 * (dv + dp / (R.rho * R.c));
  }
  return w;
}

template <int D>
Setup<D> build_shock_tube(const ShockTube& t, double eta, const Solver& scheme, double t_end) {
  Setup<D> out;
  eos::Material mat;
  if (t.material.empty()) {
    mat.name = "ideal_gas";
    mat.kind = eos::Kind::kIdealGas;
    mat.ideal.gamma = t.gamma;
  } else if (!eos::named_material(t.material, mat)) {
    throw InvalidInput("shock_tube.material", "unknown material '" + t.material + "'");
  }
  const auto mid = out.materials.add(mat);
  const double x0 = t.interface, L = t.length;
  const double rl = t.left.density, rr = t.right.density;
  // Equal masses: spacing ratio dL/dR = (rho_R/rho_L)^(1/d); N particles along one row in x.
  const double ratio = std::pow(rr / rl, 1.0 / D);
  const double dR0 = (x0 / ratio + (L - x0)) / t.particles;
  int nl = std::clamp(static_cast<int>(std::lround(x0 / (ratio * dR0))), 1, t.particles - 1);
  int nr = t.particles - nl;
  const double dxl = x0 / nl, dxr = (L - x0) / nr;
  // Transverse: periodic, wide enough for the force kernel on the coarser side.
  const double sup = force_support(scheme) * eta;
  const int ntr = D == 1 ? 1 : std::max(4, static_cast<int>(std::ceil(2.2 * sup)));
  const double W = ntr * dR0;
  const int ntl = D == 1 ? 1 : std::max(1, static_cast<int>(std::lround(W / (ratio * dR0))));
  const double tl = W / ntl, tr = W / ntr;
  const double ml = rl * dxl * std::pow(tl, D - 1), mr = rr * dxr * std::pow(tr, D - 1);
  for (int k = 1; k < D; ++k) { out.domain.box[k] = W; out.domain.lo[k] = 0; }
  const double ul = tube_energy(t.left, t), ur = tube_energy(t.right, t);
  auto add_block = [&](double xlo, int nx, double dx, int nt, double tt, double m, double rho, double vel,
                       double u, bool fixed) {
    Vec<D> lo{}, d{};
    std::array<int, D> n{};
    lo[0] = xlo; d[0] = dx; n[0] = nx;
    for (int k = 1; k < D; ++k) { d[k] = tt; n[k] = nt; }
    const double h = eta * std::pow(m / rho, 1.0 / D);
    lattice<D>(lo, n, d, [&](const Vec<D>& x) {
      Vec<D> v{};
      v[0] = vel;
      out.particles.push(x, v, m, rho, u, h, mid, fixed);
    });
  };
  add_block(0.0, nl, dxl, ntl, tl, ml, rl, t.left.velocity, ul, false);
  add_block(x0, nr, dxr, ntr, tr, mr, rr, t.right.velocity, ur, false);
  // Open ends: where a wave would reach the end of the fluid before t_end (e.g. Toro's test 5, whose
  // states stream towards the interface), extend the fluid beyond [0, length) with the end state.
  int pad_l = 0, pad_r = 0;
  if (!t.periodic) {
    const WaveReach reach = tube_wave_reach(t, mat);
    const double margin = 3.0 * force_support(scheme) * eta * std::max(dxl, dxr);
    const double need_l = reach.left * t_end * 1.2 + margin - x0;
    const double need_r = reach.right * t_end * 1.2 + margin - (L - x0);
    if (need_l > 0) pad_l = static_cast<int>(std::ceil(need_l / dxl));
    if (need_r > 0) pad_r = static_cast<int>(std::ceil(need_r / dxr));
    if (pad_l > 0) add_block(-pad_l * dxl, pad_l, dxl, ntl, tl, ml, rl, t.left.velocity, ul, false);
    if (pad_r > 0) add_block(L, pad_r, dxr, ntr, tr, mr, rr, t.right.velocity, ur, false);
    if (pad_l + pad_r > 0)
      out.notes.push_back("waves would reach the tube ends before t_end: " + std::to_string(pad_l) + " (left) and " +
                          std::to_string(pad_r) + " (right) particle layers of the end states added beyond [0, length)");
  }
  if (t.periodic) {
    out.domain.box[0] = L;
    out.notes.push_back("tube periodic in x: a mirrored interface sits at x = 0");
  } else {
    // Frozen boundary layers beyond both ends, deeper than the force kernel: they keep the end
    // states and move ballistically, so the ends behave as an infinite tube until waves arrive.
    const double hl = eta * std::pow(ml / rl, 1.0 / D), hr = eta * std::pow(mr / rr, 1.0 / D);
    const int gl = static_cast<int>(std::ceil(1.3 * force_support(scheme) * hl / dxl)) + 1;
    const int gr = static_cast<int>(std::ceil(1.3 * force_support(scheme) * hr / dxr)) + 1;
    add_block(-(gl + pad_l) * dxl, gl, dxl, ntl, tl, ml, rl, t.left.velocity, ul, true);
    add_block(L + pad_r * dxr, gr, dxr, ntr, tr, mr, rr, t.right.velocity, ur, true);
    out.notes.push_back("open tube ends: " + std::to_string(gl) + " and " + std::to_string(gr) +
                        " frozen boundary layers that move with the end states");
  }
  return out;
}

template <int D>
Setup<D> build_noh(const Noh& s, double eta) {
  Setup<D> out;
  eos::Material mat;
  mat.name = "ideal_gas";
  mat.ideal.gamma = s.gamma;
  const auto mid = out.materials.add(mat);
  Vec<D> lo, d;
  std::array<int, D> n;
  for (int k = 0; k < D; ++k) { lo[k] = -1.0; d[k] = 2.0 / s.particles; n[k] = s.particles; }
  double vol = 1;
  for (int k = 0; k < D; ++k) vol *= d[k];
  const double m = vol, h = eta * d[0];
  const double p0 = 1e-6, u0 = p0 / (s.gamma - 1.0);
  lattice<D>(lo, n, d, [&](const Vec<D>& x) {
    double r = 0;
    for (int k = 0; k < D; ++k) r += x[k] * x[k];
    r = std::sqrt(r);
    Vec<D> v{};
    if (r > 0)  // a particle at the origin (odd counts) stays at rest
      for (int k = 0; k < D; ++k) v[k] = -x[k] / r;
    out.particles.push(x, v, m, 1.0, u0, h, mid);
  });
  out.notes.push_back("Noh: lattice in [-1, 1]^d, open outer boundary, P0 = 1e-6");
  return out;
}

template <int D>
Setup<D> build_sedov(const Sedov& s, double eta) {
  Setup<D> out;
  eos::Material mat;
  mat.name = "ideal_gas";
  mat.ideal.gamma = s.gamma;
  const auto mid = out.materials.add(mat);
  Vec<D> lo, d;
  std::array<int, D> n;
  for (int k = 0; k < D; ++k) {
    lo[k] = -0.5; d[k] = 1.0 / s.particles; n[k] = s.particles;
    out.domain.box[k] = 1.0; out.domain.lo[k] = -0.5;
  }
  double vol = 1;
  for (int k = 0; k < D; ++k) vol *= d[k];
  const double m = vol, h = eta * d[0];
  const double p0 = 1e-5, u0 = p0 / (s.gamma - 1.0);
  lattice<D>(lo, n, d, [&](const Vec<D>& x) { out.particles.push(x, Vec<D>{}, m, 1.0, u0, h, mid); });
  // Deposit E with Gaussian weights of width 1.5 spacings around the centre.
  auto& P = out.particles;
  const double hd = 1.5 * d[0];
  std::vector<double> w(P.size());
  double sum = 0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    double r2 = 0;
    for (int k = 0; k < D; ++k) r2 += P.x[k][i] * P.x[k][i];
    w[i] = r2 < 9 * hd * hd ? std::exp(-r2 / (hd * hd)) : 0.0;
    sum += w[i] * P.m[i];
  }
  for (std::size_t i = 0; i < P.size(); ++i) P.u[i] += s.energy * w[i] / sum;
  out.notes.push_back("Sedov: periodic lattice in [-0.5, 0.5)^d, E deposited with a Gaussian of 1.5 spacings");
  return out;
}

template <int D>
Setup<D> build_gresho(const Gresho& s, double eta) {
  Setup<D> out;
  eos::Material mat;
  mat.name = "ideal_gas";
  mat.ideal.gamma = 5.0 / 3.0;
  const auto mid = out.materials.add(mat);
  Vec<D> lo, d;
  std::array<int, D> n;
  for (int k = 0; k < D; ++k) {
    lo[k] = -0.5; d[k] = 1.0 / s.particles; n[k] = s.particles;
    out.domain.box[k] = 1.0; out.domain.lo[k] = -0.5;
  }
  double vol = 1;
  for (int k = 0; k < D; ++k) vol *= d[k];
  const double m = vol, h = eta * d[0];
  lattice<D>(lo, n, d, [&](const Vec<D>& x) {
    const double r = std::sqrt(x[0] * x[0] + x[1] * x[1]);
    double vphi, pr;
    if (r < 0.2) { vphi = 5 * r; pr = 5 + 12.5 * r * r; }
    else if (r < 0.4) { vphi = 2 - 5 * r; pr = 9 + 12.5 * r * r - 20 * r + 4 * std::log(5 * r); }
    else { vphi = 0; pr = 3 + 4 * std::log(2.0); }
    Vec<D> v{};
    if (r > 0) { v[0] = -vphi * x[1] / r; v[1] = vphi * x[0] / r; }
    out.particles.push(x, v, m, 1.0, pr / (2.0 / 3.0), h, mid);
  });
  out.notes.push_back("Gresho-Chan vortex: periodic lattice in [-0.5, 0.5)^2");
  return out;
}

}  // namespace qdstar::scene
