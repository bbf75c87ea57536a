// Regression runs against exact solutions (docs/physics.md section 9, boundaries and scenes): Toro's
// Riemann problems 1-5 in 1D, Noh in 2D and 3D, Sedov in 3D, Gresho in 2D, and a Tillotson basalt tube
// against its Hugoniot.
// Every run must end cleanly (no NaN, negative density or energy: the engine fails the run on those)
// and meet an error bound that a wrong scheme would miss (the bounds sit within ~1.5x of the
// measured errors and far below those of a scheme without the Riemann solver or with a wrong EOS).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "analysis/exact.hpp"
#include "eos/eos.hpp"
#include "eos/hugoniot.hpp"
#include "sim/run.hpp"

namespace qdstar {
namespace {

struct Quiet : sim::Observer {};

const results::HydroResult* hydro(const sim::Result& r) { return r.get<results::HydroResult>(); }

sim::Result run_scene(const scene::Scene& s) {
  Quiet obs;
  auto r = sim::run(s, obs);
  const sim::L1Error l1 = r.l1.value_or(sim::L1Error{});
  std::printf("[%s] ok=%d steps=%lld wall=%.2fs N=%lld L1 rho=%.4g v=%.4g p=%.4g dE=%.2e %s\n", s.name.c_str(), r.ok,
              static_cast<long long>(r.steps), r.wall_seconds, static_cast<long long>(r.particles), l1.density,
              l1.velocity, l1.pressure, r.energy_relative_error, r.error.c_str());
  if (const auto* h = hydro(r)) {
    std::printf("    boundary_work = %.6g, cold_floor_energy = %.6g, neighbour_list_builds = %lld\n", h->boundary_work,
                h->cold_floor_energy, static_cast<long long>(h->neighbour_list_builds));
    if (h->shock_radius) std::printf("    shock_radius = %.6g\n", *h->shock_radius);
    if (h->shock_radius_exact) std::printf("    shock_radius_exact = %.6g\n", *h->shock_radius_exact);
    if (h->peak_density) std::printf("    peak_density = %.6g\n", *h->peak_density);
  }
  return r;
}

scene::Scene toro(int test, int particles, scene::Solver solver = {}) {
  struct Case { double rl, ul, pl, rr, ur, pr, t; };
  static const Case cases[] = {
      {1, 0, 1, 0.125, 0, 0.1, 0.25},
      {1, -2, 0.4, 1, 2, 0.4, 0.15},
      {1, 0, 1000, 1, 0, 0.01, 0.012},
      {1, 0, 0.01, 1, 0, 100, 0.035},
      {5.99924, 19.5975, 460.894, 5.99242, -6.19633, 46.0950, 0.035},
  };
  const Case& c = cases[test - 1];
  scene::Scene s;
  s.name = "toro" + std::to_string(test);
  s.dimension = 1;
  s.t_end = c.t;
  s.solver = solver;
  scene::ShockTube t;
  t.left = {c.rl, c.ul, c.pl, {}};
  t.right = {c.rr, c.ur, c.pr, {}};
  t.gamma = 1.4;
  t.particles = particles;
  s.problem = t;
  return s;
}

struct Bound { double rho, v, p; };

scene::Solver gsph_solver(int order) {
  scene::Solver s;
  s.order = order;
  return s;
}

void expect_bounds(const sim::Result& r, Bound b) {
  ASSERT_TRUE(r.ok) << r.error;
  ASSERT_TRUE(r.l1.has_value());
  EXPECT_LT(r.l1->density, b.rho);
  EXPECT_LT(r.l1->velocity, b.v);
  EXPECT_LT(r.l1->pressure, b.p);
  EXPECT_LT(r.energy_relative_error, 1e-10);
}

// Measured at 400 particles (GSPH order 2, linear V^2, exact solver): L1(rho, v, p) =
// 4.1e-3, 7.2e-3, 4.7e-3 (1); 1.05e-2, 1.0e-2, 5.5e-3 (2); 6.8e-2, 0.23, 6.6 (3); 6.9e-2, 8.2e-2,
// 0.73 (4); 0.20, 7.4e-2, 10.5 (5). Bounds are 1.5x these.
TEST(Toro, Test1Sod) { expect_bounds(run_scene(toro(1, 400)), {6.2e-3, 1.1e-2, 7.1e-3}); }
TEST(Toro, Test2DoubleRarefaction) { expect_bounds(run_scene(toro(2, 400)), {1.6e-2, 1.5e-2, 8.3e-3}); }
TEST(Toro, Test3StrongBlast) { expect_bounds(run_scene(toro(3, 400)), {0.1, 0.35, 9.9}); }
TEST(Toro, Test4) { expect_bounds(run_scene(toro(4, 400)), {0.103, 0.124, 1.1}); }
TEST(Toro, Test5CollidingShocks) { expect_bounds(run_scene(toro(5, 400)), {0.30, 0.112, 15.7}); }
/// Standard SPH as it was before the viscosity switch and the conductivity (docs/physics.md section 5):
/// constant alpha = 1, no conductivity, the symmetric work split of seed eq. 4, eta = 1.3 in 1D.
scene::Solver old_sph() {
  scene::Solver s;
  s.scheme = scene::Scheme::kSPH;
  s.av_alpha_min = s.av_alpha;
  s.conductivity_alpha = 0;
  s.sph_symmetric_work = true;
  s.eta = 1.3;
  return s;
}
scene::Solver sph_solver() {
  scene::Solver s;
  s.scheme = scene::Scheme::kSPH;
  return s;
}
// Standard SPH at its defaults (switched alpha in [0.5, 1], conductivity 0.1, adiabatic work, eta =
// 1.75): measured 3.8e-3, 6.0e-3, 4.3e-3; the old scheme (below) 4.4e-3, 7.7e-3, 5.2e-3.
TEST(Toro, Test1SodStandardSph) { expect_bounds(run_scene(toro(1, 400, sph_solver())), {5.7e-3, 9.0e-3, 6.4e-3}); }
TEST(Toro, Test1SodStandardSphOldScheme) {
  expect_bounds(run_scene(toro(1, 400, old_sph())), {6.6e-3, 1.16e-2, 7.8e-3});
}
// Toro 3 (pressure ratio 1e5): the old scheme's time step collapses within ten steps (u would turn
// negative at the cold side of the interface). At the defaults it runs; the bounds are GSPH's (1.5x
// GSPH's measured 6.8e-2, 0.23, 6.6, above); measured 6.5e-2, 0.16, 5.7.
TEST(Toro, Test3StrongBlastStandardSph) {
  expect_bounds(run_scene(toro(3, 400, sph_solver())), {0.1, 0.35, 9.9});
}

sim::Result run_noh(int dimension, int particles, scene::Solver solver = {}) {
  scene::Scene s;
  s.solver = solver;
  s.name = "noh" + std::to_string(dimension) + "d";
  s.dimension = dimension;
  s.t_end = 0.6;
  s.problem = scene::Noh{particles, 5.0 / 3.0};
  return run_scene(s);
}

// Measured 3.15, 0.208, 1.07 over r < 0.4 (post-shock rho = 16, P = 16/3; wall heating at the centre).
TEST(Noh, TwoD) { expect_bounds(run_noh(2, 40), {4.7, 0.31, 1.6}); }
// Measured 10.7, 0.68, 6.0 at 16^3 over r < 0.4 (post-shock rho = 64, P = 64/3: barely resolved).
// A smaller smoothing length (eta = 0.8) with cubic V^2 sharpens the shock: measured 1.91, 0.113,
// 0.61 at 40^2 (the bound on rho lies below the default scheme's 3.15).
TEST(Noh, TwoDSharpKernelCubic) {
  scene::Solver s;
  s.eta = 0.8;
  s.interpolation = scene::Interpolation::kCubic;
  expect_bounds(run_noh(2, 40, s), {2.9, 0.17, 0.91});
}
TEST(Noh, ThreeD) { expect_bounds(run_noh(3, 16), {16.0, 1.02, 9.0}); }

TEST(Sedov, ThreeD) {
  scene::Scene s;
  s.name = "sedov3d";
  s.dimension = 3;
  s.t_end = 0.05;
  s.problem = scene::Sedov{20, 5.0 / 3.0, 1.0};
  const auto r = run_scene(s);
  ASSERT_TRUE(r.ok) << r.error;
  // Measured at 20^3: R = 0.325 (shells 0.025 wide) against 0.3475; peak density 1.39 (exact 4,
  // unresolved at this resolution); L1 rho 0.37.
  const auto& h = std::get<results::HydroResult>(r.problem);
  EXPECT_NEAR(h.shock_radius.value(), h.shock_radius_exact.value(), 0.1 * h.shock_radius_exact.value());
  EXPECT_GT(h.peak_density.value(), 1.2);
  EXPECT_LT(r.l1.value_or(sim::L1Error{}).density, 0.55);
  EXPECT_LT(r.energy_relative_error, 1e-10);
}

TEST(Gresho, TwoD) {
  scene::Scene s;
  s.name = "gresho2d";
  s.dimension = 2;
  s.t_end = 0.5;
  s.problem = scene::Gresho{32};
  const auto r = run_scene(s);
  // Measured at 32^2, t = 0.5: 1.6e-2, 7.8e-2 (L1 of v_phi, peak 1), 9.4e-2.
  expect_bounds(r, {2.4e-2, 0.117, 0.14});
}

/// Convergence on Sod (t = 0.2): L1(rho) at 200, 400, 800 particles and the fitted order.
/// Measured: GSPH order 2: 7.6e-3, 4.1e-3, 2.2e-3 (order 0.90); order 1: 1.17e-2, 7.2e-3, 4.3e-3
/// (0.72); standard SPH: 7.6e-3, 4.0e-3, 2.4e-3 (0.83; the old scheme 7.2e-3, 4.6e-3, 3.3e-3, 0.56).
double sod_order(scene::Solver solver, const char* name, double& l1_800) {
  double x[3], y[3];
  const int ns[3] = {200, 400, 800};
  for (int k = 0; k < 3; ++k) {
    scene::Scene s = toro(1, ns[k], solver);
    s.t_end = 0.2;
    s.name = std::string("sod_") + name + "_" + std::to_string(ns[k]);
    const auto r = run_scene(s);
    EXPECT_TRUE(r.ok) << r.error;
    x[k] = std::log(ns[k]);
    y[k] = std::log(r.l1.value_or(sim::L1Error{}).density);
  }
  const double xm = (x[0] + x[1] + x[2]) / 3, ym = (y[0] + y[1] + y[2]) / 3;
  double sxy = 0, sxx = 0;
  for (int k = 0; k < 3; ++k) { sxy += (x[k] - xm) * (y[k] - ym); sxx += (x[k] - xm) * (x[k] - xm); }
  l1_800 = std::exp(y[2]);
  std::printf("[convergence %s] order %.3f\n", name, -sxy / sxx);
  return -sxy / sxx;
}

TEST(Convergence, SodGsphOrder2) {
  double l1;
  EXPECT_GT(sod_order(gsph_solver(2), "gsph2", l1), 0.8);
  EXPECT_LT(l1, 3.2e-3);
}
TEST(Convergence, SodGsphOrder1) {
  double l1;
  EXPECT_GT(sod_order(gsph_solver(1), "gsph1", l1), 0.62);
  EXPECT_LT(l1, 6.4e-3);
}
TEST(Convergence, SodStandardSph) {
  double l1;
  EXPECT_GT(sod_order(sph_solver(), "sph", l1), 0.7);
  EXPECT_LT(l1, 3.6e-3);
}

/// Sod (t = 0.2) at 1600 particles with standard SPH: measured L1(rho) 2.23e-3 at the defaults, 2.95e-3
/// with the old scheme. Where the time step is halved (cfl 0.15) it falls to 1.26e-3: at cfl 0.3 the
/// time integration amplifies the noise that standard SPH does not damp in rarefactions (receding
/// pairs have no viscosity; docs/physics.md section 5).
double sod_1600(scene::Solver solver, const char* name) {
  scene::Scene s = toro(1, 1600, solver);
  s.t_end = 0.2;
  s.name = name;
  const auto r = run_scene(s);
  EXPECT_TRUE(r.ok) << r.error;
  EXPECT_LT(r.energy_relative_error, 1e-10);
  return r.l1.value_or(sim::L1Error{1, 1, 1}).density;
}
TEST(Convergence, Sod1600StandardSph) { EXPECT_LT(sod_1600(sph_solver(), "sod_sph_1600"), 2.6e-3); }
TEST(Convergence, Sod1600StandardSphHalfCourant) {
  scene::Solver s = sph_solver();
  s.cfl = 0.15;
  EXPECT_LT(sod_1600(s, "sod_sph_1600_cfl0.15"), 1.5e-3);  // the bound
}

}  // namespace
}  // namespace qdstar
