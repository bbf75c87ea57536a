// Two-particle tests of the standard SPH pair (sph::sph_pair, sph::monaghan_pi; seed eqs. 3, 4, 7;
// Monaghan 1992; docs/physics.md section 5 "Standard SPH"), against the formulas written out here;
// the artificial conductivity (Price 2008) and the viscosity switch (Morris & Monaghan 1997), as pure
// functions and in the force loop (energy conserved to round-off, div v of a linear flow).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "neighbors/kdtree.hpp"
#include "sph/kernel.hpp"
#include "sph/sph_force.hpp"
#include "sph/sph_pair.hpp"

namespace qdstar {
namespace {

sph::SphSide<1> side(double v, double rho, double p, double c, double h) {
  sph::SphSide<1> s;
  s.v[0] = v;
  s.rho = rho;
  s.p = p;
  s.c = c;
  s.h = h;
  return s;
}

// Wendland C2 in 1D, (1/r) dW/dr = sigma/h^3 (-3 (1 - q/2)^2) with sigma = 5/8
// (docs/physics.md section 2, kernels).
double wendland_1d_dw_over_r(double r, double h) {
  const double q = r / h, t = 1 - q / 2;
  return q < 2 ? 5.0 / 8.0 / (h * h * h) * (-3 * t * t) : 0.0;
}

TEST(SphPair, AtRestAndRecedingHaveNoViscosity) {
  const sph::SphOptions o;
  const auto i = side(0, 1.2, 2.0, 1.5, 0.02), j = side(0, 0.8, 1.0, 1.3, 0.025);
  const double d = 0.015;
  const auto t = sph::sph_pair<1>(i, j, Vec<1>{d}, d * d, o);
  ASSERT_NE(t.gw, 0.0);
  EXPECT_NEAR(t.gw, 0.5 * (wendland_1d_dw_over_r(d, 0.02) + wendland_1d_dw_over_r(d, 0.025)), 1e-12 * std::abs(t.gw));
  EXPECT_DOUBLE_EQ(t.F, 2.0 / (1.2 * 1.2) + 1.0 / (0.8 * 0.8));
  EXPECT_EQ(t.w, 0.0);
  // Receding (i on the right moving right): Pi = 0.
  const auto r = sph::sph_pair<1>(side(0.3, 1.2, 2.0, 1.5, 0.02), j, Vec<1>{d}, d * d, o);
  EXPECT_DOUBLE_EQ(r.F, t.F);
  EXPECT_EQ(sph::monaghan_pi(0.1, d * d, 0.02, 1.0, 1.0, o.alpha, o.beta), 0.0);
  // The adiabatic work factor of i is its own P/rho^2 (no viscosity here); the symmetric one half of F.
  EXPECT_DOUBLE_EQ(t.Fu, 2.0 / (1.2 * 1.2));
  sph::SphOptions sym;
  sym.symmetric_work = true;
  EXPECT_DOUBLE_EQ(sph::sph_pair<1>(i, j, Vec<1>{d}, d * d, sym).Fu, 0.5 * t.F);
}

TEST(SphPair, ApproachingPairGetsMonaghanViscosity) {
  sph::SphOptions o;
  o.alpha = 1.0;
  o.beta = 2.0;
  const double d = 0.015, U = 0.4;
  auto i = side(-U, 1.0, 1.0, 1.2, 0.02), j = side(U, 1.0, 1.0, 1.2, 0.02);
  const auto t = sph::sph_pair<1>(i, j, Vec<1>{d}, d * d, o);
  const double vr = -2 * U * d, h = 0.02, mu = h * vr / (d * d + 0.01 * h * h);
  const double pi = (-1.0 * 1.2 * mu + 2.0 * mu * mu) / 1.0;
  EXPECT_GT(pi, 0.0);  // viscous pressure: the pair is pushed apart harder
  EXPECT_NEAR(t.F, 2.0 + pi, 1e-14 * (2.0 + pi));
  EXPECT_NEAR(t.Fu, 1.0 + 0.5 * pi, 1e-14 * (2.0 + pi));
  EXPECT_DOUBLE_EQ(t.w, -2 * U);
  EXPECT_DOUBLE_EQ(t.vgw, vr * t.gw);
  // Per-particle alphas: the pair uses their mean in the linear term.
  i.alpha = 0.2;
  j.alpha = 0.6;
  const double pi2 = (-0.4 * 1.2 * mu + 2.0 * mu * mu) / 1.0;
  EXPECT_NEAR(sph::sph_pair<1>(i, j, Vec<1>{d}, d * d, o).F, 2.0 + pi2, 1e-14 * (2.0 + pi2));
}

TEST(SphPair, OutsideBothKernels) {
  const auto i = side(0, 1, 1, 1, 0.01), j = side(0, 1, 1, 1, 0.009);
  const double d = 0.0201;
  EXPECT_EQ(sph::sph_pair<1>(i, j, Vec<1>{d}, d * d, sph::SphOptions{}).gw, 0.0);
}

TEST(SphConductivity, AntisymmetricAndZeroForUniformU) {
  const double dwdr = -3.7, rhobar = 0.8, vu = sph::conductivity_signal(1.0, 0.4, rhobar, -0.3, false);
  EXPECT_DOUBLE_EQ(vu, std::sqrt(0.6 / 0.8));  // Price (2008) eq. 28
  EXPECT_DOUBLE_EQ(sph::conductivity_signal(1.0, 0.4, rhobar, -0.3, true), 0.3);  // with gravity: |v_ij . e|
  const double cij = sph::conductivity(0.5, vu, 2.0, 1.5, dwdr, rhobar);
  EXPECT_DOUBLE_EQ(cij, 0.5 * vu * 0.5 * dwdr / rhobar);
  EXPECT_LT(cij, 0.0);  // heat flows from the hotter particle i to j
  EXPECT_EQ(cij, -sph::conductivity(0.5, vu, 1.5, 2.0, dwdr, rhobar));
  EXPECT_EQ(sph::conductivity(0.5, vu, 1.5, 1.5, dwdr, rhobar), 0.0);
}

TEST(SphSwitch, DecaysInSmoothFlowAndRisesInAShock) {
  sph::SphOptions o;  // alpha in [0.5, 1], tau = h / (0.1 c)
  const double h = 0.01, c = 1.0, tau = h / (o.decay * c);
  EXPECT_EQ(sph::switch_alpha(0.8, -50.0, h, c, 0.0, o), 0.8);  // dt = 0: unchanged
  // No compression: exponential decay towards alpha_min with time constant tau.
  EXPECT_NEAR(sph::switch_alpha(1.0, 0.0, h, c, tau, o), o.alpha_min + (1.0 - o.alpha_min) * std::exp(-1.0), 1e-14);
  EXPECT_NEAR(sph::switch_alpha(1.0, 3.0, h, c, 20 * tau, o), o.alpha_min, 1e-8);  // expansion: no source
  // A shock (div v = -50/s, |div v| tau = 5): alpha rises towards its equilibrium near alpha_max.
  const double eq = (o.alpha_min / tau + 50.0 * o.alpha) / (1 / tau + 50.0);
  double a = o.alpha_min;
  for (int s = 0; s < 100; ++s) a = sph::switch_alpha(a, -50.0, h, c, 0.1 * tau, o);
  EXPECT_NEAR(a, eq, 1e-3 * eq);
  EXPECT_GT(a, 0.9 * o.alpha);
  // Many small steps and one long step agree (the update is exact for frozen coefficients).
  double b = 0.6;
  for (int s = 0; s < 10; ++s) b = sph::switch_alpha(b, -7.0, h, c, 0.01, o);
  EXPECT_NEAR(b, sph::switch_alpha(0.6, -7.0, h, c, 0.1, o), 1e-14);
}

/// A 1D periodic row of n particles, spacing 1/n, with velocity v(x) and internal energy u(x).
Particles<1> row(int n, double (*v)(double), double (*u)(double)) {
  Particles<1> p;
  p.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double x = (i + 0.5) / n;
    const auto k = static_cast<std::size_t>(i);
    p.x[0][k] = x;
    p.v[0][k] = v(x);
    p.m[k] = 1.0 / n;
    p.rho[k] = 1.0;
    p.u[k] = u(x);
    p.p[k] = (2.0 / 3.0) * p.u[k];
    p.c[k] = std::sqrt(5.0 / 9.0 * p.u[k]);
    p.h[k] = 1.75 / n;
    p.id[k] = static_cast<std::uint64_t>(i);
  }
  return p;
}

/// Every pair within 2.2 h (brute force, ascending j), self excluded.
void lists(const Particles<1>& p, const Domain<1>& dom, neighbors::NeighborList& nl) {
  std::vector<std::vector<std::uint32_t>> all(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = 0; j < p.size(); ++j)
      if (j != i && std::abs(dom.separation(p.pos(i), p.pos(j))[0]) < 2.2 * p.h[i])
        all[i].push_back(static_cast<std::uint32_t>(j));
  nl.assign(all);
}

TEST(SphConductivity, ForceLoopConservesEnergyAndLeavesUniformUAlone) {
  Domain<1> dom;
  dom.box[0] = 1.0;
  neighbors::NeighborList nl;
  // At rest (xdot* = 0: no pressure work), u varying: only conduction changes u, and sum m du = 0.
  auto p = row(200, [](double) { return 0.0; }, [](double x) { return 1.0 + 0.5 * std::sin(6.283185307179586 * x); });
  for (std::size_t i = 0; i < p.size(); ++i) p.p[i] = 1.0 + 0.3 * std::cos(12.566370614359172 * p.x[0][i]);
  lists(p, dom, nl);
  sph::SphOptions o;
  sph::sph_force<1>(p, dom, nl, o, 0.0);
  double sum = 0, scale = 0;
  for (std::size_t i = 0; i < p.size(); ++i) { sum += p.m[i] * p.du[i]; scale += std::abs(p.m[i] * p.du[i]); }
  EXPECT_GT(scale, 1e-3);  // the term acts
  EXPECT_LT(std::abs(sum), 1e-14 * scale);
  // Hot particles lose energy: du < 0 at the maximum of u (x = 0.25).
  EXPECT_LT(p.du[50], 0.0);
  EXPECT_GT(p.du[150], 0.0);
  // Uniform u, pressure varying: nothing to conduct.
  auto q = row(200, [](double) { return 0.0; }, [](double) { return 1.0; });
  for (std::size_t i = 0; i < q.size(); ++i) q.p[i] = 1.0 + 0.3 * std::cos(12.566370614359172 * q.x[0][i]);
  sph::sph_force<1>(q, dom, nl, o, 0.0);
  for (std::size_t i = 0; i < q.size(); ++i) EXPECT_EQ(q.du[i], 0.0);
}

TEST(SphSwitch, ForceLoopRaisesAlphaWhereTheFlowConverges) {
  Domain<1> dom;
  dom.box[0] = 1.0;
  neighbors::NeighborList nl;
  // v = -0.5 sin(2 pi x): converging around x = 0 (div v = -pi), diverging around x = 0.5 (div v = +pi).
  auto p = row(400, [](double x) { return -0.5 * std::sin(6.283185307179586 * x); }, [](double) { return 1.0; });
  lists(p, dom, nl);
  sph::SphOptions o;
  const double dt = 0.01;
  sph::sph_force<1>(p, dom, nl, o, dt);  // alphas start at alpha_min (the store held 0)
  const std::size_t conv = 0, div = 200;  // x = 1/800 (converging) and x = 0.50125 (diverging)
  const double div_v = -3.14159 * std::cos(6.283185307179586 * p.x[0][conv]);
  EXPECT_NEAR(p.alpha[conv], sph::switch_alpha(o.alpha_min, div_v, p.h[conv], p.c[conv], dt, o), 1e-4);
  EXPECT_GT(p.alpha[conv], o.alpha_min + 0.01);
  EXPECT_EQ(p.alpha[div], o.alpha_min);  // no source, already at the floor
  // Switch off (alpha_min = alpha): alpha stays constant.
  sph::SphOptions off;
  off.alpha_min = off.alpha;
  sph::sph_force<1>(p, dom, nl, off, dt);
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_EQ(p.alpha[i], 1.0);
}

}  // namespace
}  // namespace qdstar
