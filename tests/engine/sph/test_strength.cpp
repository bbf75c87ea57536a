// Elastic-perfectly plastic strength (sph/strength.hpp; docs/physics.md section 10c), against exact
// results: Hooke's law and the Jaumann rate on uniaxial strain and rigid rotation; the invariant of a
// D < 3 run equals the 3D solid's; the radial return lands on the yield surface; and, through the
// whole standard SPH step, basalt carries a longitudinal wave at sqrt((K + 4 mu/3) / rho) in 1D and a
// shear wave at sqrt(mu / rho) in 2D (a fluid carries none), with total energy conserved and, past
// the yield stress, sqrt(3 J2) never above it.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "scene/builders.hpp"
#include "sim/simulation.hpp"
#include "sph/strength.hpp"

namespace qdstar {
namespace {

constexpr double kMu = 22.7e9, kY = 3.5e9, kRho = 2700.0, kA = 26.7e9;  // basalt (eos::named_material)

TEST(Strength, HookeOnUniaxialStrainGivesTheLongitudinalModulus) {
  const double e = 1e3;  // d v_x / d x, 1/s
  sph::Tensor<3> G{};
  G[0][0] = e;
  const auto d3 = sph::stress_rate<3>({}, G, kMu);
  EXPECT_DOUBLE_EQ(d3[0][0], 4.0 / 3.0 * kMu * e);
  EXPECT_DOUBLE_EQ(d3[1][1], -2.0 / 3.0 * kMu * e);
  EXPECT_DOUBLE_EQ(d3[2][2], -2.0 / 3.0 * kMu * e);
  EXPECT_DOUBLE_EQ(d3[0][1], 0.0);
  // 1D is the same solid: S_xx at the same rate, and the same invariant.
  const auto d1 = sph::stress_rate<1>({}, {{{e}}}, kMu);
  EXPECT_DOUBLE_EQ(d1[0][0], d3[0][0]);
  EXPECT_DOUBLE_EQ(sph::second_invariant<1>(d1), sph::second_invariant<3>(d3));
  // 2D plane strain: the same again, S_zz implied.
  sph::Tensor<2> G2{};
  G2[0][0] = e;
  const auto d2 = sph::stress_rate<2>({}, G2, kMu);
  EXPECT_DOUBLE_EQ(d2[1][1], d3[1][1]);
  EXPECT_DOUBLE_EQ(sph::second_invariant<2>(d2), sph::second_invariant<3>(d3));
}

TEST(Strength, JaumannRateRotatesTheStressRigidly) {
  // v = omega z x r: G = [[0, -w], [w, 0]]; no strain, so dS/dt is the rotation's: Omega S - S Omega.
  const double w = 50.0, s = 1e8;
  const sph::Tensor<2> G{{{0.0, -w}, {w, 0.0}}};
  const sph::Tensor<2> S{{{s, 0.0}, {0.0, -s}}};
  const auto d = sph::stress_rate<2>(S, G, kMu);
  EXPECT_DOUBLE_EQ(d[0][0], 0.0);
  EXPECT_DOUBLE_EQ(d[1][1], 0.0);
  EXPECT_DOUBLE_EQ(d[0][1], 2.0 * w * s);
  EXPECT_DOUBLE_EQ(d[1][0], 2.0 * w * s);
  // A rotation leaves J2 unchanged: S : dS/dt = 0.
  double sd = 0;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) sd += S[a][b] * d[a][b];
  EXPECT_EQ(sd, 0.0);
}

TEST(Strength, RadialReturnLandsOnTheYieldSurface) {
  const sph::Tensor<3> S{{{3e9, 1e9, 0.0}, {1e9, -1e9, 0.5e9}, {0.0, 0.5e9, -2e9}}};
  const double j2 = sph::second_invariant<3>(S);
  ASSERT_GT(std::sqrt(3 * j2), kY);
  const double f = sph::von_mises_factor(j2, kY);
  EXPECT_NEAR(std::sqrt(3 * f * f * j2), kY, 1e-6);
  EXPECT_EQ(sph::von_mises_factor(0.0, kY), 1.0);
  EXPECT_EQ(sph::von_mises_factor(j2, 2 * std::sqrt(3 * j2)), 1.0);  // inside: untouched
  // Thermal softening: linear to 0 at the melt energy, and 0 beyond.
  EXPECT_DOUBLE_EQ(sph::yield_stress(kY, 0.0, 3.4e6), kY);
  EXPECT_DOUBLE_EQ(sph::yield_stress(kY, 1.7e6, 3.4e6), 0.5 * kY);
  EXPECT_DOUBLE_EQ(sph::yield_stress(kY, 5e6, 3.4e6), 0.0);
}

TEST(Strength, CorrectedGradientIsExactForALinearField) {
  // Any neighbours, volumes and kernel gradients: the corrected sum returns a linear field's gradient.
  const sph::Tensor<3> g_true{{{1.0, -2.0, 0.5}, {0.3, 0.0, 4.0}, {-1.5, 2.5, 1.0}}};
  sph::Tensor<3> G{}, M{};
  unsigned seed = 12345;
  auto uni = [&] { seed = seed * 1103515245u + 12345u; return static_cast<double>((seed >> 8) & 0xffff) / 65536.0 - 0.5; };
  for (int j = 0; j < 40; ++j) {
    std::array<double, 3> dx, w;  // x_j - x_i and grad_i W_ij
    for (int k = 0; k < 3; ++k) { dx[k] = uni(); w[k] = -dx[k] * (1 + uni()); }
    const double vol = 0.5 + uni();
    for (int k = 0; k < 3; ++k) {
      double dv = 0;
      for (int m = 0; m < 3; ++m) dv += g_true[k][m] * dx[m];
      for (int l = 0; l < 3; ++l) { G[k][l] += vol * dv * w[l]; M[k][l] += vol * w[k] * dx[l]; }
    }
  }
  const auto g = sph::corrected_gradient<3>(G, M);
  for (int k = 0; k < 3; ++k)
    for (int m = 0; m < 3; ++m) EXPECT_NEAR(g[k][m], g_true[k][m], 1e-12) << k << m;
  // A singular M (one neighbour) leaves the raw sum.
  sph::Tensor<2> m1{{{1.0, 0.0}, {0.0, 0.0}}}, g1{{{2.0, 3.0}, {4.0, 5.0}}};
  EXPECT_EQ(sph::corrected_gradient<2>(g1, m1), g1);
}

TEST(Strength, PairTermsConserveEnergy) {
  // The pair's power into both particles' kinetic energy equals minus the power into their u.
  const sph::Tensor<2> Ti{{{1.0, 0.3}, {0.3, -0.7}}}, Tj{{{-0.2, 0.5}, {0.5, 0.4}}};
  const std::array<double, 2> g{0.8, -0.6}, vi{1.5, -0.2}, vj{-0.4, 0.9};
  const double mi = 2.0, mj = 3.0;
  const auto ai = sph::stress_pair_accel<2>(Ti, Tj, g);
  const auto aj = sph::stress_pair_accel<2>(Tj, Ti, {-g[0], -g[1]});
  double kin = 0;
  for (int k = 0; k < 2; ++k) kin += mi * mj * (ai[k] * vi[k] + aj[k] * vj[k]);
  const std::array<double, 2> w{vi[0] - vj[0], vi[1] - vj[1]}, wj{-w[0], -w[1]};
  const double heat = mi * mj * (sph::stress_pair_work<2>(Ti, w, g) + sph::stress_pair_work<2>(Tj, wj, {-g[0], -g[1]}));
  EXPECT_NEAR(kin + heat, 0.0, 1e-14);
  for (int k = 0; k < 2; ++k) EXPECT_NEAR(ai[k] + aj[k], 0.0, 1e-15);  // momentum: m_i m_j (a_i + a_j) = 0
}

/// Basalt (tension allowed: this is a wave about the reference state) in a periodic box of side 1 m
/// along each axis, on a lattice of n per axis, with v_dir = amp sin(2 pi x_wave) and standard SPH
/// (a constant alpha of 0.1, no conductivity). Records the mode's amplitude 2/N sum v_dir sin(...)
/// every step until t_end.
template <int D>
struct Wave {
  std::vector<double> t, a;
  double energy_error = 0;
  double max_yield_ratio = 0;  ///< largest sqrt(3 J2) / Y over particles and steps
  double us_per_particle_step = 0;  ///< wall time of the steps, us per particle and step
};

template <int D>
Wave<D> standing_wave(bool strength, int n, int dir, int wave_axis, double amp, double t_end) {
  scene::Setup<D> s;
  eos::Material basalt;
  EXPECT_TRUE(eos::named_material("basalt", basalt));
  basalt.policy.p_floor = -std::numeric_limits<double>::infinity();
  s.materials.add(basalt);
  Vec<D> lo{}, d{};
  std::array<int, D> cells{};
  for (int k = 0; k < D; ++k) { d[k] = 1.0 / n; cells[k] = n; s.domain.box[k] = 1.0; }
  double vol = 1;
  for (int k = 0; k < D; ++k) vol *= d[k];
  scene::lattice<D>(lo, cells, d, [&](Vec<D> x) {
    Vec<D> v{};
    v[dir] = amp * std::sin(2 * std::numbers::pi * x[wave_axis]);
    s.particles.push(x, v, kRho * vol, kRho, 0.0, d[0], 0);
  });
  scene::Solver solver;
  solver.scheme = scene::Scheme::kSPH;
  solver.av_alpha = solver.av_alpha_min = 0.1;
  solver.conductivity_alpha = 0;
  sim::Extras ex;
  ex.strength = strength;
  sim::Simulation<D> sim(std::move(s.particles), s.domain, std::move(s.materials), solver, scene::default_eta(solver, D), ex);
  sim.initialise();
  Wave<D> w;
  const auto mode = [&] {
    const auto& p = sim.particles();
    double m = 0;
    for (std::size_t i = 0; i < p.size(); ++i) m += p.v[dir][i] * std::sin(2 * std::numbers::pi * p.x[wave_axis][i]);
    return 2.0 * m / static_cast<double>(p.size());
  };
  double wall = 0;
  while (sim.time() < t_end) {
    w.t.push_back(sim.time());
    w.a.push_back(mode());
    const auto t0 = std::chrono::steady_clock::now();
    sim.step(t_end, 1e-12);
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto& p = sim.particles();
    for (std::size_t i = 0; strength && i < p.size(); ++i) {
      sph::Tensor<D> S;
      for (int k = 0; k < D; ++k)
        for (int l = 0; l < D; ++l) S[k][l] = p.S[k][l][i];
      w.max_yield_ratio = std::max(w.max_yield_ratio, std::sqrt(3 * sph::second_invariant<D>(S)) / sph::yield_stress(kY, p.u[i], 3.4e6));
    }
  }
  w.energy_error = sim.energy_relative_error();
  w.us_per_particle_step = 1e6 * wall / static_cast<double>(sim.steps() * static_cast<std::int64_t>(sim.particles().size()));
  return w;
}

/// Times at which the recorded amplitude changes sign (linear interpolation).
std::vector<double> zero_crossings(const std::vector<double>& t, const std::vector<double>& a) {
  std::vector<double> z;
  for (std::size_t k = 1; k < a.size(); ++k)
    if ((a[k - 1] > 0) != (a[k] > 0)) z.push_back(t[k - 1] + (t[k] - t[k - 1]) * a[k - 1] / (a[k - 1] - a[k]));
  return z;
}

TEST(Strength, LongitudinalWaveRunsAtTheElasticSpeedIn1D) {
  const double c_bulk = std::sqrt(kA / kRho), c_long = std::sqrt((kA + 4.0 / 3.0 * kMu) / kRho);
  for (const bool strength : {false, true}) {
    const double c = strength ? c_long : c_bulk, period = 1.0 / c;  // wavelength 1 m
    const auto w = standing_wave<1>(strength, 200, 0, 0, 0.1, 0.8 * period);
    const auto z = zero_crossings(w.t, w.a);
    ASSERT_GE(z.size(), 2u) << "strength " << strength;
    const double measured = 2.0 * (z[1] - z[0]);  // T/4 to 3T/4
    std::printf("1D longitudinal wave, strength %d: period %.5e s, exact %.5e (%+.3f%%), energy error %.1e\n", strength,
                measured, period, 100 * (measured / period - 1), w.energy_error);
    EXPECT_NEAR(measured / period, 1.0, 0.01) << "strength " << strength;
    EXPECT_LT(w.energy_error, 1e-6);
  }
}

TEST(Strength, ShearWaveRunsAtTheShearSpeedIn2DAndAFluidCarriesNone) {
  const double c_shear = std::sqrt(kMu / kRho), period = 1.0 / c_shear;
  // v_x = amp sin(2 pi y): a transverse standing wave, at 20 and 40 particles a wavelength. Its period
  // is long by the bias of standard SPH's kernel sums on a lattice in the stress divergence (the
  // velocity gradient is corrected): +3.9% and +1.6% at 20 and 40 (+4.5% and +2.1% with the raw
  // gradient; docs/physics.md section 10c).
  double err[2];
  for (const int n : {20, 40}) {
    const auto w = standing_wave<2>(true, n, 0, 1, 0.1, 0.8 * period);
    const auto z = zero_crossings(w.t, w.a);
    ASSERT_GE(z.size(), 2u);
    const double measured = 2.0 * (z[1] - z[0]);
    err[n == 40] = measured / period - 1;
    std::printf("2D shear wave, %d a wavelength: period %.5e s, exact %.5e (%+.3f%%), energy error %.1e\n", n, measured,
                period, 100 * err[n == 40], w.energy_error);
    EXPECT_LT(w.energy_error, 1e-6);
  }
  EXPECT_LT(std::abs(err[1]), 0.03);
  EXPECT_LT(std::abs(err[1]), 0.6 * std::abs(err[0]));  // converging
  const auto fluid = standing_wave<2>(false, 20, 0, 1, 0.1, 0.8 * period);
  EXPECT_TRUE(zero_crossings(fluid.t, fluid.a).empty());
  EXPECT_NEAR(fluid.a.back(), 0.1, 0.01);  // the shear flow just persists
}

TEST(Strength, ResumesBitForBitWithItsStress) {
  // Half a P wave, a checkpoint, the rest; against the same run straight through.
  auto make = [] {
    scene::Setup<1> s;
    eos::Material basalt;
    EXPECT_TRUE(eos::named_material("basalt", basalt));
    basalt.policy.p_floor = -std::numeric_limits<double>::infinity();
    s.materials.add(basalt);
    s.domain.box[0] = 1.0;
    for (int i = 0; i < 100; ++i) {
      const double x = (i + 0.5) / 100;
      s.particles.push({x}, {300.0 * std::sin(2 * std::numbers::pi * x)}, kRho / 100, kRho, 0.0, 0.01, 0);
    }
    scene::Solver solver;
    solver.scheme = scene::Scheme::kSPH;
    sim::Extras ex;
    ex.strength = true;
    return sim::Simulation<1>(std::move(s.particles), s.domain, std::move(s.materials), solver, scene::default_eta(solver, 1), ex);
  };
  auto straight = make(), first = make(), resumed = make();
  straight.initialise();
  first.initialise();
  for (int k = 0; k < 40; ++k) { straight.step(1, 1e-12); first.step(1, 1e-12); }
  sim::Checkpoint cp;
  first.save(cp, "sim.");
  ASSERT_EQ(cp.arrays.count("sim.p.S00"), 1u);
  resumed.restore(cp, "sim.");
  for (int k = 0; k < 40; ++k) { straight.step(1, 1e-12); resumed.step(1, 1e-12); }
  EXPECT_EQ(resumed.particles().S[0][0], straight.particles().S[0][0]);
  EXPECT_EQ(resumed.particles().x[0], straight.particles().x[0]);
  EXPECT_EQ(resumed.particles().u, straight.particles().u);
  double smax = 0;
  for (double v : straight.particles().S[0][0]) smax = std::max(smax, std::abs(v));
  EXPECT_GT(smax, 1e8);  // the stress is not trivially 0
}

TEST(Strength, RunsIn3DThroughTheGenericPairLoop) {
  // 3D with strength takes the per-particle pair loop (not the vectorised blocks): a P wave along x
  // at 16 a wavelength. At this resolution standard SPH's own error sets the period (the fluid's is
  // +4.8% long, +1.9% at 24), so the solid's is held to the fluid's: the same relative error within 1%
  // (measured +5.2% against +4.8%), energy conserved.
  double rel[2];
  for (const bool strength : {false, true}) {
    const double period = 1.0 / std::sqrt((kA + (strength ? 4.0 / 3.0 * kMu : 0.0)) / kRho);
    const auto w = standing_wave<3>(strength, 16, 0, 0, 0.1, 0.8 * period);
    const auto z = zero_crossings(w.t, w.a);
    ASSERT_GE(z.size(), 2u);
    rel[strength] = 2.0 * (z[1] - z[0]) / period;
    std::printf("3D P wave, 16 a wavelength, strength %d: period / exact %.5f, energy error %.1e, %.2f us a particle-step\n",
                strength, rel[strength], w.energy_error, w.us_per_particle_step);
    EXPECT_LT(w.energy_error, 1e-6);
  }
  EXPECT_NEAR(rel[1] / rel[0], 1.0, 0.01);
  EXPECT_NEAR(rel[0], 1.0, 0.06);
}

TEST(Strength, PastTheYieldStressTheStressStaysOnTheSurface) {
  // amp 600 m/s: a strain of about 0.13, where Hooke's law alone would give 1.5 |S_xx| = 12 GPa.
  const double period = 1.0 / std::sqrt((kA + 4.0 / 3.0 * kMu) / kRho);
  const auto w = standing_wave<1>(true, 200, 0, 0, 600.0, 0.3 * period);
  std::printf("1D yielding wave: max sqrt(3 J2)/Y %.15f, energy error %.1e\n", w.max_yield_ratio, w.energy_error);
  EXPECT_LE(w.max_yield_ratio, 1.0 + 1e-12);
  EXPECT_GT(w.max_yield_ratio, 0.999);  // it did yield
  EXPECT_LT(w.energy_error, 1e-4);
}

TEST(Strength, NeedsStandardSph) {
  scene::Setup<1> s;
  eos::Material basalt;
  ASSERT_TRUE(eos::named_material("basalt", basalt));
  s.materials.add(basalt);
  s.particles.push({0.0}, {0.0}, 1.0, kRho, 0.0, 0.01, 0);
  scene::Solver solver;  // GSPH
  sim::Extras ex;
  ex.strength = true;
  EXPECT_THROW(sim::Simulation<1>(std::move(s.particles), s.domain, std::move(s.materials), solver, 1.0, ex), InvalidInput);
}

}  // namespace
}  // namespace qdstar
