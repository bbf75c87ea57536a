// Golden two-particle tests of the Godunov SPH pair (sph::gsph_pair; Inutsuka 2002, J. Comput. Phys.
// 179, 238; the seed's eqs. 8-9; docs/physics.md section 4 "Godunov SPH"). Each number is checked
// against an evaluation written out here independently of the engine: the kernel normalisation by
// quadrature, the star pressure by bisection on the shock jump condition (Toro 2009 eq. 4.6), and the
// pair equations of docs/physics.md section 4.1 (equations) written out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sph/gsph_pair.hpp"
#include "sph/vec.hpp"

namespace qdstar {
namespace {

constexpr double kGamma = 1.4;

/// (1/r) dW_F/dr of the GSPH force kernel at H = sqrt2 h (docs/physics.md section 2, kernels), with the
/// normalisation of f(q) = exp(-q^2) - exp(-qc^2) (1 + qc^2 - q^2), qc = 2.5, integrated by Simpson's
/// rule in 1D: W = f(r/H) / (I H), so (1/r) dW/dr = -2 (exp(-q^2) - exp(-qc^2)) / (I H^3).
double force_kernel_1d(double r, double h) {
  const double H = std::numbers::sqrt2 * h, qc = 2.5, ec = std::exp(-qc * qc);
  const int n = 20000;
  double I = 0;
  for (int k = 0; k <= n; ++k) {
    const double q = -qc + 2 * qc * k / n;
    const double f = std::exp(-q * q) - ec * (1 + qc * qc - q * q);
    I += (k == 0 || k == n ? 1 : k % 2 ? 4 : 2) * f;
  }
  I *= 2 * qc / n / 3;
  const double q = r / H;
  return -2 * (std::exp(-q * q) - ec) / (I * H * H * H);
}

/// P* of two equal ideal-gas states (rho, p) meeting at +-U: two shocks, u* = 0, and
/// (p* - p) sqrt(A / (p* + B)) = U with A = 2/((g+1) rho), B = (g-1) p/(g+1) (Toro 2009 eq. 4.6).
double symmetric_shock_pstar(double rho, double p, double U) {
  const double A = 2 / ((kGamma + 1) * rho), B = (kGamma - 1) / (kGamma + 1) * p;
  double lo = p, hi = p + 100 * rho * U * U + 100 * p;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    ((mid - p) * std::sqrt(A / (mid + B)) < U ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

template <int D>
sph::GsphSide<D> gas(double m, double rho, double p, double h) {
  sph::GsphSide<D> s;
  s.m = m;
  s.rho = rho;
  s.p = p;
  s.c = std::sqrt(kGamma * p / rho);
  s.h = h;
  s.gamma = kGamma;
  return s;
}

sph::GsphOptions first_order_point() {
  sph::GsphOptions o;
  o.order = 1;
  o.interpolation = sph::Interpolation::kPoint;
  return o;
}

// Pair at rest, equal states, dt = 0: u* = 0 and P* = P, so du/dt = -S - v . a = 0 on both; the
// pressure alone pushes the two apart, equally and oppositely: a_i = -m_j P (2/rho^2) g r.
TEST(GsphPairGolden, PairAtRest) {
  const double m = 0.01, rho = 1.0, p = 1.0, h = 0.01, d = 0.01;
  const auto si = gas<1>(m, rho, p, h), sj = gas<1>(m, rho, p, h);
  const Vec<1> r{d};
  const auto out = sph::gsph_pair<1>(si, sj, r, d * d, 0.0, first_order_point());
  ASSERT_TRUE(out.active);
  EXPECT_EQ(out.ustar, 0.0);
  EXPECT_NEAR(out.pstar, p, 1e-15 * p);
  EXPECT_EQ(out.s_i, 0.0);
  EXPECT_EQ(out.s_j, 0.0);
  const double a_expect = -m * p * (2 / (rho * rho)) * force_kernel_1d(d, h) * d;
  EXPECT_GT(out.a_i[0], 0.0);  // i sits on the right: pushed to +x
  EXPECT_NEAR(out.a_i[0], a_expect, 1e-10 * a_expect);
  EXPECT_EQ(out.a_j[0], -out.a_i[0]);
  // du/dt = -S - xdot* . a with xdot* = v = 0 (docs/physics.md section 4.1, equations): zero on both sides.
  EXPECT_EQ(-out.s_i - si.v[0] * out.a_i[0], 0.0);
  EXPECT_EQ(-out.s_j - sj.v[0] * out.a_j[0], 0.0);
  EXPECT_EQ(out.vsig, si.c + sj.c);
}

// A particle at rest between two mirror-image neighbours at rest feels no net force. Its pressure is
// above theirs, so both interfaces move away from it (u* points outwards) and it cools by expanding:
// du/dt = -(s from each side) < 0, the two sides contributing equally.
TEST(GsphPairGolden, AtRestBetweenMirrorNeighboursNoNetForce) {
  const double h = 0.012, d = 0.01;
  const auto mid = gas<3>(0.02, 1.3, 2.0, h), side = gas<3>(0.015, 1.1, 1.5, 0.011);
  const Vec<3> r{0.6 * d, -0.3 * d, 0.2 * d};
  const double r2 = sph::dot<3>(r, r);
  const auto right = sph::gsph_pair<3>(mid, side, r, r2, 0.0, sph::GsphOptions{});  // side on the left
  const auto left = sph::gsph_pair<3>(side, mid, r, r2, 0.0, sph::GsphOptions{});   // side on the right
  ASSERT_TRUE(right.active && left.active);
  double amax = 0;
  for (int k = 0; k < 3; ++k) amax = std::max(amax, std::abs(right.a_i[k]));
  ASSERT_GT(amax, 0.0);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(right.a_i[k] + left.a_j[k], 0.0, 1e-14 * amax);
  EXPECT_NEAR(right.s_i, left.s_j, 1e-14 * std::abs(right.s_i));
  EXPECT_LT(right.ustar, 0.0);  // the interface left of the particle moves left
  EXPECT_GT(left.ustar, 0.0);   // the one right of it moves right
  EXPECT_LT(-right.s_i - left.s_j, 0.0);
}

// A head-on collision of equal states at +-U (order 1, point V^2, exact solver): P* from the shock
// jump condition, u* = 0, a repulsive force, heating du/dt = U |a| > 0 on both, m_i a_i = -m_j a_j.
TEST(GsphPairGolden, PairCollidingPushesApartAndHeats) {
  const double m = 0.01, rho = 1.0, p = 1.0, h = 0.01, d = 0.011, U = 0.5;
  auto si = gas<1>(m, rho, p, h), sj = gas<1>(m, rho, p, h);
  si.v[0] = -U;  // i on the right moves left
  sj.v[0] = U;   // j on the left moves right
  const Vec<1> r{d};
  const auto out = sph::gsph_pair<1>(si, sj, r, d * d, 0.0, first_order_point());
  ASSERT_TRUE(out.active);
  const double pstar = symmetric_shock_pstar(rho, p, U);
  EXPECT_GT(pstar, p);
  EXPECT_NEAR(out.pstar, pstar, 1e-11 * pstar);
  EXPECT_NEAR(out.ustar, 0.0, 1e-14 * U);
  const double a_expect = -m * pstar * (2 / (rho * rho)) * force_kernel_1d(d, h) * d;
  EXPECT_NEAR(out.a_i[0], a_expect, 1e-10 * a_expect);
  EXPECT_GT(out.a_i[0], 0.0);
  EXPECT_LT(out.a_j[0], 0.0);
  EXPECT_EQ(si.m * out.a_i[0], -sj.m * out.a_j[0]);
  const double du_i = -out.s_i - si.v[0] * out.a_i[0], du_j = -out.s_j - sj.v[0] * out.a_j[0];
  EXPECT_GT(du_i, 0.0);
  EXPECT_NEAR(du_i, U * a_expect, 1e-10 * U * a_expect);
  EXPECT_NEAR(du_j, du_i, 1e-15 * du_i);
  EXPECT_EQ(out.vsig, si.c + sj.c + 3 * 2 * U);
}

/// A generic 3D pair: unequal masses, densities, h, velocities and gradients, order 2, linear V^2.
struct Generic3D {
  sph::GsphSide<3> si = gas<3>(0.012, 1.4, 2.5, 0.0125), sj = gas<3>(0.008, 0.9, 1.2, 0.0105);
  Vec<3> r{0.007, -0.004, 0.003};
  Generic3D() {
    si.v = {-0.3, 0.1, 0.05};
    sj.v = {0.2, -0.05, 0.1};
    si.grad_rho = {20, -5, 3};
    sj.grad_rho = {25, -2, 1};
    si.grad_p = {40, -10, 6};
    sj.grad_p = {35, -4, 2};
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l < 3; ++l) {
        si.grad_v[k][l] = -5.0 + k - 0.5 * l;
        sj.grad_v[k][l] = -4.0 + 0.5 * k + l;
      }
  }
};

// Conservation by one pair (docs/physics.md section 4.1, equations): sum m a = 0, and a step of dt with the
// time-centred velocities xdot* = v + a dt/2 and du/dt = -s - xdot* . a keeps the pair's total
// energy sum m (v^2/2 + u) to round-off.
template <class Family>
void check_pair_conservation() {
  for (auto interp : {sph::Interpolation::kPoint, sph::Interpolation::kLinear, sph::Interpolation::kCubic}) {
    Generic3D g;
    sph::GsphOptions opt;
    opt.interpolation = interp;
    const double dt = 2e-4, r2 = sph::dot<3>(g.r, g.r);
    const auto out = sph::gsph_pair<3, Family>(g.si, g.sj, g.r, r2, dt, opt);
    ASSERT_TRUE(out.active);
    double scale = 0;
    for (int k = 0; k < 3; ++k) {
      scale = std::max(scale, std::abs(g.si.m * out.a_i[k]));
      EXPECT_NEAR(g.si.m * out.a_i[k] + g.sj.m * out.a_j[k], 0.0, 1e-15 * scale);
    }
    ASSERT_GT(scale, 0.0);
    EXPECT_NEAR(g.si.m * out.s_i + g.sj.m * out.s_j, 0.0, 1e-15 * std::abs(g.si.m * out.s_i));
    // One step of the pair alone: the kinetic and internal energy changes cancel, to the round-off
    // of the energies involved.
    double de = 0, scale_e = 0;
    for (const auto* side : {&g.si, &g.sj}) {
      const bool is_i = side == &g.si;
      const Vec<3>& a = is_i ? out.a_i : out.a_j;
      const double s = is_i ? out.s_i : out.s_j;
      double xa = 0, v0 = 0, v1 = 0;
      for (int k = 0; k < 3; ++k) {
        xa += (side->v[k] + 0.5 * dt * a[k]) * a[k];
        v0 += side->v[k] * side->v[k];
        const double vn = side->v[k] + dt * a[k];
        v1 += vn * vn;
      }
      const double dkin = 0.5 * side->m * (v1 - v0), dint = side->m * dt * (-s - xa);
      de += dkin + dint;
      scale_e += 0.5 * side->m * (v0 + v1) + std::abs(dint);
    }
    EXPECT_NEAR(de, 0.0, 1e-14 * scale_e) << "interpolation " << static_cast<int>(interp);
    EXPECT_NE(out.ustar, 0.0);  // the test exercises the u* term
  }
}

TEST(GsphPairGolden, MomentumAndEnergyConservedPairwise) { check_pair_conservation<sph::GaussianGsphKernel<3>>(); }
TEST(GsphPairGolden, MomentumAndEnergyConservedPairwiseWendland) {
  check_pair_conservation<sph::WendlandC2GsphKernel<3>>();
}

// The compact family's pair with point interpolation and equal h is standard SPH's pressure term
// with P* in place of P: a_i = -m_j P* (2/rho_i^2... per side) grad W(r, h) (docs/physics.md section 4.1).
TEST(GsphPairGolden, WendlandPointPairIsSphWithPstar) {
  Generic3D g;
  g.sj.h = g.si.h;
  sph::GsphOptions opt;
  opt.order = 1;
  opt.interpolation = sph::Interpolation::kPoint;
  const double r2 = sph::dot<3>(g.r, g.r);
  const auto out = sph::gsph_pair<3, sph::WendlandC2GsphKernel<3>>(g.si, g.sj, g.r, r2, 1e-4, opt);
  ASSERT_TRUE(out.active);
  const double gw = sph::WendlandC2Kernel<3>::dw_over_r(r2, g.si.h);
  ASSERT_LT(gw, 0.0);
  for (int k = 0; k < 3; ++k) {
    const double expect = -g.sj.m * out.pstar * (1 / (g.si.rho * g.si.rho) + 1 / (g.sj.rho * g.sj.rho)) * gw * g.r[k];
    EXPECT_NEAR(out.a_i[k], expect, 1e-13 * std::abs(expect));
  }
  // Beyond 2 h the compact pair is inactive (the Gaussian's reaches 3.54 h).
  const double far = 2.01 * g.si.h / std::sqrt(r2);
  const Vec<3> rf{g.r[0] * far, g.r[1] * far, g.r[2] * far};
  EXPECT_FALSE((sph::gsph_pair<3, sph::WendlandC2GsphKernel<3>>(g.si, g.sj, rf, sph::dot<3>(rf, rf), 1e-4, opt).active));
  EXPECT_TRUE((sph::gsph_pair<3>(g.si, g.sj, rf, sph::dot<3>(rf, rf), 1e-4, opt).active));
}

/// Reflection through the plane normal to n (unit): v -> v - 2 (v . n) n; tensors T -> R T R.
Vec<3> reflect(const Vec<3>& v, const Vec<3>& n) {
  const double vn = sph::dot<3>(v, n);
  return {v[0] - 2 * vn * n[0], v[1] - 2 * vn * n[1], v[2] - 2 * vn * n[2]};
}
sph::GsphSide<3> reflect(sph::GsphSide<3> s, const Vec<3>& n) {
  s.v = reflect(s.v, n);
  s.grad_rho = reflect(s.grad_rho, n);
  s.grad_p = reflect(s.grad_p, n);
  std::array<Vec<3>, 3> t{};
  for (int k = 0; k < 3; ++k)
    for (int l = 0; l < 3; ++l)
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          t[k][l] += (static_cast<double>(k == a) - 2 * n[k] * n[a]) * s.grad_v[a][b] *
                     (static_cast<double>(b == l) - 2 * n[b] * n[l]);
  s.grad_v = t;
  return s;
}

// Mirror symmetry: reflecting the pair through the plane between the particles puts j on the
// right and i on the left; the pair function then returns the reflected result with i and j swapped
// (a -> R a, s_i <-> s_j, u* -> -u*, same P* and signal speed).
TEST(GsphPairGolden, MirrorSymmetry) {
  for (auto interp : {sph::Interpolation::kPoint, sph::Interpolation::kLinear, sph::Interpolation::kCubic}) {
    for (int order : {1, 2}) {
      Generic3D g;
      sph::GsphOptions opt;
      opt.order = order;
      opt.interpolation = interp;
      const double dt = 2e-4, r2 = sph::dot<3>(g.r, g.r), ds = std::sqrt(r2);
      const Vec<3> n{g.r[0] / ds, g.r[1] / ds, g.r[2] / ds};
      const auto out = sph::gsph_pair<3>(g.si, g.sj, g.r, r2, dt, opt);
      // The reflected configuration: old j (reflected) at the right end, old i at the left; the
      // separation right - left is again r.
      const auto mir = sph::gsph_pair<3>(reflect(g.sj, n), reflect(g.si, n), g.r, r2, dt, opt);
      ASSERT_TRUE(out.active && mir.active);
      const Vec<3> ra_i = reflect(out.a_i, n), ra_j = reflect(out.a_j, n);
      double amax = 0;
      for (int k = 0; k < 3; ++k) amax = std::max(amax, std::abs(out.a_i[k]));
      const double tol = 1e-12;
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(mir.a_i[k], ra_j[k], tol * amax);
        EXPECT_NEAR(mir.a_j[k], ra_i[k], tol * amax);
      }
      EXPECT_NEAR(mir.s_i, out.s_j, tol * std::abs(out.s_j));
      EXPECT_NEAR(mir.s_j, out.s_i, tol * std::abs(out.s_i));
      EXPECT_NEAR(mir.pstar, out.pstar, tol * out.pstar);
      EXPECT_NEAR(mir.ustar, -out.ustar, tol * std::abs(out.ustar));
      EXPECT_NEAR(mir.vsig, out.vsig, tol * out.vsig);
    }
  }
}

// Beyond both force kernels (r >= 2.5 sqrt2 max(h_i, h_j)) the pair does nothing.
TEST(GsphPairGolden, OutsideSupportInactive) {
  const auto si = gas<1>(0.01, 1.0, 1.0, 0.01), sj = gas<1>(0.01, 1.0, 1.0, 0.008);
  const double d = 2.5 * std::numbers::sqrt2 * 0.01 * 1.0000001;
  const auto out = sph::gsph_pair<1>(si, sj, Vec<1>{d}, d * d, 0.0, sph::GsphOptions{});
  EXPECT_FALSE(out.active);
  EXPECT_EQ(out.a_i[0], 0.0);
  EXPECT_EQ(out.s_i, 0.0);
}

}  // namespace
}  // namespace qdstar
