// qdstar engine: builders for self-gravitating bodies (docs/physics.md section 10b, "Bodies", "Evrard collapse").
//  - hcp_ball: a hexagonal close-packed lattice cut to a sphere (low noise, isotropic to second order).
//  - hydrostatic_profile: rho(r) of a Tillotson sphere at u = 0 in hydrostatic equilibrium,
//    dP/dr = -G M(r) rho / r^2 with P = A mu + B mu^2 (cold compressed branch), by fixed-point
//    iteration; the lattice radii are remapped so that equal-mass particles follow it.
//  - evrard_cloud: Evrard (1988) rho = 1/(2 pi r) by stretching a uniform lattice, r' = r^(3/2).
// Units: SI (m, kg, kg/m^3, Pa); the Evrard cloud is dimensionless.
#pragma once
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "eos/eos.hpp"

namespace qdstar::scene {

using Point3 = std::array<double, 3>;

/// HCP lattice points with nearest-neighbour distance d (m) inside the ball |x| < R (m).
inline std::vector<Point3> hcp_ball(double R, double d) {
  std::vector<Point3> out;
  const double dy = std::sqrt(3.0) / 2 * d, dz = std::sqrt(6.0) / 3 * d;
  const int nx = static_cast<int>(R / d) + 2, ny = static_cast<int>(R / dy) + 2, nz = static_cast<int>(R / dz) + 2;
  for (int k = -nz; k <= nz; ++k)
    for (int j = -ny; j <= ny; ++j)
      for (int i = -nx; i <= nx; ++i) {
        const int jm = ((j % 2) + 2) % 2, km = ((k % 2) + 2) % 2;
        const Point3 p{(i + 0.5 * jm + 0.5 * km) * d, (j + km / 3.0) * dy, k * dz};
        if (p[0] * p[0] + p[1] * p[1] + p[2] * p[2] < R * R) out.push_back(p);
      }
  return out;
}

/// Nearest-neighbour distance of an HCP lattice that puts about n points in a ball of radius R.
inline double hcp_spacing(double R, long n) {
  const double volume = 4.0 / 3.0 * std::numbers::pi * R * R * R;
  return std::cbrt(std::sqrt(2.0) * volume / static_cast<double>(n));
}

/// Hydrostatic density profile of a cold Tillotson sphere of outer radius R, on `bins` shells.
struct Profile {
  std::vector<double> r, rho, mass, p;  ///< shell outer radius (m), density (kg/m^3), enclosed mass (kg), pressure (Pa)
  double total_mass() const { return mass.back(); }
  double central_pressure() const { return p.front(); }
};

inline Profile hydrostatic_profile(const eos::TillotsonParams& t, double R, double G, int bins = 2000) {
  Profile pr;
  const auto n = static_cast<std::size_t>(bins);
  pr.r.resize(n); pr.rho.assign(n, t.rho0); pr.mass.resize(n); pr.p.assign(n, 0.0);
  const double dr = R / bins;
  for (std::size_t i = 0; i < n; ++i) pr.r[i] = (static_cast<double>(i) + 1) * dr;
  for (int it = 0; it < 20; ++it) {
    double M = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double r0 = pr.r[i] - dr, r1 = pr.r[i];
      M += 4.0 / 3.0 * std::numbers::pi * (r1 * r1 * r1 - r0 * r0 * r0) * pr.rho[i];
      pr.mass[i] = M;
    }
    double P = 0;  // integrate inwards from P(R) = 0
    for (std::size_t i = n; i-- > 0;) {
      P += G * pr.mass[i] * pr.rho[i] / (pr.r[i] * pr.r[i]) * dr;
      pr.p[i] = P;
      // Invert P = A mu + B mu^2 (u = 0, mu >= 0).
      const double mu = t.B > 0 ? (-t.A + std::sqrt(t.A * t.A + 4 * t.B * P)) / (2 * t.B) : P / t.A;
      pr.rho[i] = t.rho0 * (1 + mu);
    }
  }
  return pr;
}

/// Radius (m) that encloses the mass fraction f of the profile (linear in the shell).
inline double radius_of_mass_fraction(const Profile& pr, double f) {
  const double target = f * pr.total_mass();
  double m0 = 0, r0 = 0;
  for (std::size_t i = 0; i < pr.r.size(); ++i) {
    if (pr.mass[i] >= target) {
      // Within the shell, M grows as r^3.
      const double a = (target - m0) / (pr.mass[i] - m0);
      return std::cbrt(r0 * r0 * r0 + a * (pr.r[i] * pr.r[i] * pr.r[i] - r0 * r0 * r0));
    }
    m0 = pr.mass[i];
    r0 = pr.r[i];
  }
  return pr.r.back();
}

/// Evrard cloud: lattice points of a uniform unit ball stretched to rho = 1/(2 pi r) (M(<r) = r^2).
inline std::vector<Point3> evrard_cloud(long n) {
  auto pts = hcp_ball(1.0, hcp_spacing(1.0, n));
  for (auto& p : pts) {
    const double r = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    if (r <= 0) continue;
    const double s = std::sqrt(r);  // r' / r = r^(1/2)
    for (auto& c : p) c *= s;
  }
  return pts;
}

}  // namespace qdstar::scene
