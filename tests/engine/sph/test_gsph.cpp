// Godunov SPH and standard SPH invariants: V^2 interpolation identities, pair antisymmetry
// (momentum conserved to round-off), total energy conserved to round-off by the time-centred update,
// left-right mirror symmetry.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "scene/builders.hpp"
#include "sim/simulation.hpp"
#include "sph/gsph_pair.hpp"
#include "sph/kernel_sums.hpp"
#include "sph/sph_force.hpp"

namespace qdstar {
namespace {

TEST(GsphPair, V2InterpolationIdentities) {
  // Equal volumes: every interpolation gives 1/rho^2.
  EXPECT_DOUBLE_EQ(sph::v2_linear(0.5, 0.5, 0.1, 0.2), 0.25);
  EXPECT_NEAR(sph::v2_cubic(0.5, 0.5, 0.0, 0.0, 0.1, 0.2), 0.25, 1e-15);
  // A linear V(s) is reproduced exactly by the Hermite cubic, so both give the same V^2.
  const double Va = 0.4, Vb = 0.7, ds = 0.05, slope = (Vb - Va) / ds, h = 0.06;
  EXPECT_NEAR(sph::v2_cubic(Va, Vb, slope, slope, ds, h), sph::v2_linear(Vb, Va, ds, h), 1e-13);
  // Linear: <V^2> = h^2 C^2 / 4 + D^2 exceeds the square of the mean.
  EXPECT_GT(sph::v2_linear(Vb, Va, ds, h), 0.25 * (Va + Vb) * (Va + Vb));
}

TEST(GsphPair, LimiterKeepsInterfaceBetweenNeighbours) {
  EXPECT_EQ(sph::limited_slope(1.0, -0.5), 0.0);   // opposite sign: zero
  EXPECT_EQ(sph::limited_slope(3.0, 1.0), 2.0);    // limited to twice the pair slope
  EXPECT_EQ(sph::limited_slope(-0.5, -1.0), -0.5); // small slopes kept
  EXPECT_EQ(sph::trace_distance(1.0, 5.0, 1.0), 0.0);
}

/// A disordered periodic box: perturbed lattice, random velocities, internal energies.
template <int D>
scene::Setup<D> random_box(int n_per_axis, unsigned seed) {
  scene::Setup<D> s;
  eos::Material mat;
  mat.name = "ideal_gas";
  mat.ideal.gamma = 5.0 / 3.0;
  s.materials.add(mat);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Vec<D> lo{}, d{};
  std::array<int, D> n{};
  for (int k = 0; k < D; ++k) { d[k] = 1.0 / n_per_axis; n[k] = n_per_axis; s.domain.box[k] = 1.0; }
  double vol = 1;
  for (int k = 0; k < D; ++k) vol *= d[k];
  scene::lattice<D>(lo, n, d, [&](Vec<D> x) {
    Vec<D> v;
    for (int k = 0; k < D; ++k) { x[k] = s.domain.wrap(k, x[k] + 0.2 * d[k] * uni(rng)); v[k] = 0.3 * uni(rng); }
    s.particles.push(x, v, vol * (1 + 0.2 * uni(rng)), 1.0, 1.0 + 0.5 * uni(rng), d[0], 0);
  });
  return s;
}

template <int D>
void check_conservation(scene::Solver solver, int n_per_axis, int steps) {
  auto setup = random_box<D>(n_per_axis, 7);
  const double eta = solver.eta > 0 ? solver.eta : scene::default_eta(solver, D);
  sim::Simulation<D> sim(std::move(setup.particles), setup.domain, std::move(setup.materials), solver, eta);
  sim.initialise();
  // Pair antisymmetry: the sum of m a vanishes to round-off relative to the sum of |m a|.
  const auto& p = sim.particles();
  Vec<D> sum{};
  double scale = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int k = 0; k < D; ++k) { sum[k] += p.m[i] * p.a[k][i]; scale += std::abs(p.m[i] * p.a[k][i]); }
  ASSERT_GT(scale, 0.0);
  for (int k = 0; k < D; ++k) EXPECT_LT(std::abs(sum[k]), 1e-13 * scale);
  const double e0 = sim.total_energy();
  const Vec<D> p0 = sim.momentum();
  for (int s = 0; s < steps; ++s) sim.step(1.0, 1e-12);
  EXPECT_LT(std::abs(sim.total_energy() - e0), 1e-12 * e0) << "energy drift over " << steps << " steps";
  const Vec<D> p1 = sim.momentum();
  for (int k = 0; k < D; ++k) EXPECT_NEAR(p1[k], p0[k], 1e-13 * scale * 1e-3 + 1e-14);
  // The run moved: the test would notice a scheme that does nothing.
  EXPECT_GT(sim.time(), 0.0);
  EXPECT_GT(std::abs(sim.particles().u[0] - 1.0) + std::abs(sim.particles().v[0][0]), 0.0);
}

/// Lists with radius (support x h x widen) for every particle, then the density, EOS and gradient
/// passes over them: what a step does before its force loop.
template <class K>
neighbors::NeighborList prepare_passes(Particles<3>& p, const scene::Setup<3>& s, double support, double widen,
                                       double eta) {
  std::vector<double> radius(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) radius[i] = support * p.h[i] * widen;
  neighbors::KdTree<3> tree;
  tree.build(p, s.domain, radius);
  neighbors::NeighborList nl;
  tree.lists(true, nl);
  EXPECT_EQ((sph::density_pass<3, K>(p, s.domain, nl, eta)), p.size());
  sph::eos_pass<3>(p, s.materials);
  sph::gradient_pass<3, K>(p, s.domain, nl);
  return nl;
}

/// The density and gradient passes over lists with a thin and a thick skin: bit for bit the same h,
/// rho and gradients (the summed neighbours are those inside the support, in index order), which
/// is what lets a resumed run, whose lists are built at other steps, repeat a run exactly.
/// One disordered box prepared twice, over lists of radius support x h and 1.5 times that.
template <class K>
struct TwoSkins {
  scene::Setup<3> s;
  Particles<3> a, b;
  neighbors::NeighborList la, lb;
  TwoSkins(int n_per_axis, unsigned seed, double eta, double support) : s(random_box<3>(n_per_axis, seed)) {
    for (std::size_t i = 0; i < s.particles.size(); ++i) s.particles.h[i] = eta * std::cbrt(s.particles.m[i]);
    a = s.particles;
    sph::eos_pass<3>(a, s.materials);
    b = a;
    la = prepare_passes<K>(a, s, support, 1.0, eta);
    lb = prepare_passes<K>(b, s, support, 1.5, eta);
  }
};

template <class K>
void check_skin_invariance() {
  TwoSkins<K> t(14, 5, 1.4, 1.6 * K::kSupport);
  const Particles<3>&a = t.a, &b = t.b;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.h[i], b.h[i]) << i;
    ASSERT_EQ(a.rho[i], b.rho[i]) << i;
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(a.grad_rho[k][i], b.grad_rho[k][i]) << i;
      ASSERT_EQ(a.grad_p[k][i], b.grad_p[k][i]) << i;
      for (int l = 0; l < 3; ++l) ASSERT_EQ(a.grad_v[k][l][i], b.grad_v[k][l][i]) << i;
    }
  }
  EXPECT_NE(a.grad_rho[0][0], 0.0);  // the passes ran on a disordered set
}

/// The 3D force loop (vectorised passes over each particle's pairs, sph/gsph_block.hpp) against the
/// pure pair function gsph_pair() summed pair by pair: the same accelerations and du/dt to round-off,
/// for each interpolation, both orders and the iterative and acoustic solvers.
template <class F>
void check_block_against_pairs(sph::GsphOptions opt) {
  using K = typename F::Density;
  auto s = random_box<3>(10, 9);
  const double eta = F::kSupport > 3.0 ? 1.0 : 1.55;
  for (std::size_t i = 0; i < s.particles.size(); ++i) s.particles.h[i] = eta * std::cbrt(s.particles.m[i]);
  Particles<3>& p = s.particles;
  const neighbors::NeighborList nl = prepare_passes<K>(p, s, F::kSupport, 1.3, eta);
  const double dt = 1e-3;
  sph::PairWorkspace<3> ws;
  sph::gsph_force<3, F>(p, s.domain, nl, s.materials, opt, dt, ws);
  std::vector<std::array<double, 3>> a(p.size(), {0, 0, 0});
  std::vector<double> S(p.size(), 0.0);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t q = nl.begin(i); q < nl.end(i); ++q) {
      const std::size_t j = nl.index[q];
      if (j <= i) continue;
      const Vec<3> r = s.domain.separation(p.pos(i), p.pos(j));
      const auto pr = sph::gsph_pair<3, F>(sph::gsph_side<3>(p, s.materials, i, opt.needs_gradients()),
                                           sph::gsph_side<3>(p, s.materials, j, opt.needs_gradients()), r,
                                           sph::dot<3>(r, r), dt, opt);
      for (int k = 0; k < 3; ++k) { a[i][k] += pr.a_i[k]; a[j][k] += pr.a_j[k]; }
      S[i] += pr.s_i;
      S[j] += pr.s_j;
    }
  double scale = 0, worst = 0, worst_du = 0, scale_du = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    double xa = 0;
    for (int k = 0; k < 3; ++k) {
      scale = std::max(scale, std::abs(a[i][k]));
      worst = std::max(worst, std::abs(p.a[k][i] - a[i][k]));
      xa += (p.v[k][i] + 0.5 * dt * a[i][k]) * a[i][k];
    }
    const double du = -S[i] - xa;
    scale_du = std::max(scale_du, std::abs(du));
    worst_du = std::max(worst_du, std::abs(p.du[i] - du));
  }
  ASSERT_GT(scale, 0.0);
  EXPECT_LT(worst, 1e-12 * scale);
  EXPECT_LT(worst_du, 1e-11 * scale_du);
}

sph::GsphOptions gsph_options(int order, sph::Interpolation interp, sph::IdealSolver solver) {
  sph::GsphOptions o;
  o.order = order;
  o.interpolation = interp;
  o.solver.ideal = solver;
  return o;
}

TEST(GsphBlock, MatchesThePairFunctionGaussian) {
  using F = sph::GaussianGsphKernel<3>;
  check_block_against_pairs<F>(gsph_options(2, sph::Interpolation::kLinear, sph::IdealSolver::kExact));
  check_block_against_pairs<F>(gsph_options(1, sph::Interpolation::kPoint, sph::IdealSolver::kExact));
  check_block_against_pairs<F>(gsph_options(2, sph::Interpolation::kCubic, sph::IdealSolver::kVanLeer));
}

TEST(GsphBlock, MatchesThePairFunctionWendland) {
  using F = sph::WendlandC2GsphKernel<3>;
  check_block_against_pairs<F>(gsph_options(2, sph::Interpolation::kLinear, sph::IdealSolver::kExact));
  check_block_against_pairs<F>(gsph_options(1, sph::Interpolation::kLinear, sph::IdealSolver::kAcoustic));
  check_block_against_pairs<F>(gsph_options(1, sph::Interpolation::kCubic, sph::IdealSolver::kExact));
}

/// The 3D standard SPH force loop (vectorised blocks, sph/sph_block.hpp) against sph_pair() summed
/// pair by pair over the lists, as the 1D and 2D loops do: the same a, du/dt, signal speeds and
/// switched alphas to round-off. gravity: an external acceleration, which also selects the
/// conductivity's signal speed |w|.
void check_sph_block_against_pairs(const sph::SphOptions& opt, bool gravity) {
  using K = sph::WendlandC2Kernel<3>;
  auto s = random_box<3>(10, 11);
  const double eta = 1.55;
  for (std::size_t i = 0; i < s.particles.size(); ++i) s.particles.h[i] = eta * std::cbrt(s.particles.m[i]);
  Particles<3>& p = s.particles;
  const neighbors::NeighborList nl = prepare_passes<K>(p, s, K::kSupport, 1.3, eta);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uni(0.5, 1.0);
  for (std::size_t i = 0; i < p.size(); ++i) p.alpha[i] = uni(rng);  // varied alphas within [0.5, 1]
  p.fixed[7] = 1;  // one frozen particle: its xdot* is v
  std::array<std::vector<double>, 3> ext;
  for (auto& e : ext) e.assign(p.size(), 0.25);
  const double dt = 1e-3;
  Particles<3> q = p;
  sph::sph_force<3>(p, s.domain, nl, opt, dt, gravity ? &ext : nullptr);
  for (auto& al : q.alpha) al = std::clamp(al, opt.alpha_min, opt.alpha);  // as the loop starts
  // The reference: the pair-by-pair sums of the 1D/2D loops, written out.
  const std::size_t n = q.size();
  std::vector<std::array<double, 3>> a(n, {0, 0, 0});
  std::vector<double> vsig(n), divv(n, 0.0), du(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    vsig[i] = q.c[i];
    for (std::size_t t = nl.begin(i); t < nl.end(i); ++t) {
      const std::size_t j = nl.index[t];
      const Vec<3> r = s.domain.separation(q.pos(i), q.pos(j));
      const auto pt = sph::sph_pair<3>(sph::sph_side<3>(q, i), sph::sph_side<3>(q, j), r, sph::dot<3>(r, r), opt);
      if (pt.gw == 0.0) continue;
      for (int k = 0; k < 3; ++k) a[i][k] -= q.m[j] * pt.F * pt.gw * r[k];
      vsig[i] = std::max(vsig[i], q.c[i] + q.c[j] - 3.0 * std::min(0.0, pt.w));
      divv[i] -= q.m[j] * pt.vgw / q.rho[i];
    }
    if (gravity) for (int k = 0; k < 3; ++k) a[i][k] += ext[k][i];
  }
  auto xdot = [&](std::size_t i, int k) { return q.v[k][i] + (q.fixed[i] ? 0.0 : 0.5 * dt * a[i][k]); };
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t t = nl.begin(i); t < nl.end(i); ++t) {
      const std::size_t j = nl.index[t];
      const Vec<3> r = s.domain.separation(q.pos(i), q.pos(j));
      const double r2 = sph::dot<3>(r, r);
      const auto pt = sph::sph_pair<3>(sph::sph_side<3>(q, i), sph::sph_side<3>(q, j), r, r2, opt);
      if (pt.gw == 0.0) continue;
      double vg = 0;
      for (int k = 0; k < 3; ++k) vg += (xdot(i, k) - xdot(j, k)) * pt.gw * r[k];
      du[i] += q.m[j] * pt.Fu * vg;
      const double rhobar = 0.5 * (q.rho[i] + q.rho[j]);
      const double vu = sph::conductivity_signal(q.p[i], q.p[j], rhobar, pt.w, gravity);
      du[i] += q.m[j] * sph::conductivity(opt.alpha_u, vu, q.u[i], q.u[j], pt.gw * std::sqrt(r2), rhobar);
    }
  double scale = 0, worst = 0, scale_du = 0, worst_du = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      scale = std::max(scale, std::abs(a[i][k]));
      worst = std::max(worst, std::abs(p.a[k][i] - a[i][k]));
    }
    scale_du = std::max(scale_du, std::abs(du[i]));
    worst_du = std::max(worst_du, std::abs(p.du[i] - du[i]));
    ASSERT_NEAR(p.vsig[i], vsig[i], 1e-14 * vsig[i]) << i;  // w = v.r/|r|: an FMA where the CPU has it
    const double alpha = opt.switched() ? sph::switch_alpha(q.alpha[i], divv[i], q.h[i], q.c[i], dt, opt) : q.alpha[i];
    ASSERT_NEAR(p.alpha[i], alpha, 1e-12) << i;
  }
  ASSERT_GT(scale, 0.0);
  ASSERT_GT(scale_du, 0.0);
  EXPECT_LT(worst, 1e-12 * scale);
  EXPECT_LT(worst_du, 1e-12 * scale_du);
}

TEST(SphBlock, MatchesThePairFunction) {
  sph::SphOptions o;  // the defaults: switch, conductivity, own-pressure work
  check_sph_block_against_pairs(o, false);
  check_sph_block_against_pairs(o, true);
  sph::SphOptions old;  // the old scheme: constant alpha, no conductivity, symmetric work
  old.alpha_min = old.alpha;
  old.alpha_u = 0;
  old.symmetric_work = true;
  check_sph_block_against_pairs(old, false);
}

/// The 3D SPH force loop over lists with a thin and a thick skin: bit for bit the same a, du/dt, signal
/// speeds and alphas (the blocks hold the pairs inside a kernel, in index order).
TEST(SphBlock, IndependentOfTheListSkin) {
  using K = sph::WendlandC2Kernel<3>;
  TwoSkins<K> t(12, 13, 1.55, 1.3 * K::kSupport);
  Particles<3>&a = t.a, &b = t.b;
  sph::SphOptions o;
  sph::sph_force<3>(a, t.s.domain, t.la, o, 1e-3);
  sph::sph_force<3>(b, t.s.domain, t.lb, o, 1e-3);
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (int k = 0; k < 3; ++k) ASSERT_EQ(a.a[k][i], b.a[k][i]) << i;
    ASSERT_EQ(a.du[i], b.du[i]) << i;
    ASSERT_EQ(a.vsig[i], b.vsig[i]) << i;
    ASSERT_EQ(a.alpha[i], b.alpha[i]) << i;
  }
  EXPECT_NE(a.du[0], 0.0);
}

/// The vectorised gather of separations: the same bits as Domain::separation, periodic and open axes.
TEST(Gather, SeparationsAreDomainSeparations) {
  Domain<3> dom;
  dom.box = {1.0, 0.0, 2.5};  // x and z periodic, y open
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const std::size_t n = 301;
  std::array<std::vector<double>, 3> x;
  for (auto& c : x) c.resize(n);
  for (std::size_t j = 0; j < n; ++j) { x[0][j] = uni(rng); x[1][j] = 3 * uni(rng) - 1; x[2][j] = 2.5 * uni(rng); }
  x[0][5] = 0.75;  // exactly half a period from xi on x: stays unwrapped, as Domain::separation
  std::vector<std::uint32_t> idx(n);
  for (std::size_t s = 0; s < n; ++s) idx[s] = static_cast<std::uint32_t>((s * 37) % n);
  const Vec<3> xi{0.25, 0.5, 1.0};
  std::array<std::vector<double>, 3> r;
  for (auto& c : r) c.resize(n);
  std::vector<double> r2(n);
  const double* xs[3] = {x[0].data(), x[1].data(), x[2].data()};
  double* rs[3] = {r[0].data(), r[1].data(), r[2].data()};
  sph::detail::separations(xs, xi.data(), dom.box.data(), idx.data(), n, rs, r2.data());
  for (std::size_t s = 0; s < n; ++s) {
    const std::uint32_t j = idx[s];
    const Vec<3> d = dom.separation(xi, {x[0][j], x[1][j], x[2][j]});
    for (int k = 0; k < 3; ++k) ASSERT_EQ(r[k][s], d[k]) << s << " axis " << k;
    ASSERT_NEAR(r2[s], sph::dot<3>(d, d), 1e-15 * sph::dot<3>(d, d)) << s;  // FMA where the CPU has it
  }
}

TEST(Passes, IndependentOfTheListSkinGaussian) { check_skin_invariance<sph::GaussianKernel<3>>(); }
TEST(Passes, IndependentOfTheListSkinWendland) { check_skin_invariance<sph::WendlandC2Kernel<3>>(); }

scene::Solver gsph(int order, scene::Interpolation interp, scene::RiemannSolver rs = scene::RiemannSolver::kExact) {
  scene::Solver s;
  s.order = order;
  s.interpolation = interp;
  s.riemann = rs;
  return s;
}

TEST(GsphConservation, Order2Linear2D) { check_conservation<2>(gsph(2, scene::Interpolation::kLinear), 24, 30); }
TEST(GsphConservation, Order1Point3D) { check_conservation<3>(gsph(1, scene::Interpolation::kPoint), 10, 10); }
TEST(GsphConservation, Order2Cubic3DVanLeer) {
  check_conservation<3>(gsph(2, scene::Interpolation::kCubic, scene::RiemannSolver::kVanLeer), 10, 10);
}
TEST(GsphConservation, Order2Linear1DAcoustic) {
  check_conservation<1>(gsph(2, scene::Interpolation::kLinear, scene::RiemannSolver::kAcoustic), 200, 50);
}
TEST(GsphConservation, Order2LinearWendland3D) {
  scene::Solver s = gsph(2, scene::Interpolation::kLinear);
  s.kernel = scene::Kernel::kWendlandC2;
  check_conservation<3>(s, 10, 10);
}
TEST(GsphConservation, Order2CubicWendland2D) {
  scene::Solver s = gsph(2, scene::Interpolation::kCubic);
  s.kernel = scene::Kernel::kWendlandC2;
  check_conservation<2>(s, 24, 30);
}
TEST(SphConservation, Monaghan2D) {
  scene::Solver s;
  s.scheme = scene::Scheme::kSPH;
  check_conservation<2>(s, 24, 30);
}
TEST(SphConservation, Monaghan3D) {  // the pair-once vectorised blocks
  scene::Solver s;
  s.scheme = scene::Scheme::kSPH;
  check_conservation<3>(s, 10, 10);
}

/// Two equal streams colliding at x = 0.5: the solution is mirror-symmetric about the interface.
template <int D>
void check_mirror(scene::Solver solver) {
  scene::ShockTube t;
  t.left = {1.0, 1.0, 1.0, {}};
  t.right = {1.0, -1.0, 1.0, {}};
  t.particles = 200;
  const double eta = scene::default_eta(solver, D);
  auto setup = scene::build_shock_tube<D>(t, eta, solver, 0.1);
  sim::Simulation<D> sim(std::move(setup.particles), setup.domain, std::move(setup.materials), solver, eta);
  sim.initialise();
  while (sim.time() < 0.1) sim.step(0.1 - sim.time(), 1e-9);
  const auto& p = sim.particles();
  std::vector<std::pair<double, double>> xs;  // (x, rho) of the moving particles
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.fixed[i]) xs.push_back({p.x[0][i], p.rho[i]});
  std::sort(xs.begin(), xs.end());
  // Mirror images agree to what the scheme's inner solves allow: h from Newton to 1e-10, p* to 1e-12,
  // the small-jump acoustic switch (applied to both mirror pairs alike), amplified over ~150 steps.
  const double tol = 1e-8;
  double max_rho = 0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const auto& a = xs[i];
    const auto& b = xs[xs.size() - 1 - i];
    EXPECT_NEAR(a.first - 0.5, 0.5 - b.first, tol);
    EXPECT_NEAR(a.second, b.second, tol * a.second);
    max_rho = std::max(max_rho, a.second);
  }
  EXPECT_GT(max_rho, 1.5);  // the collision did compress the gas
}

TEST(Mirror, GsphOrder2) { check_mirror<1>(gsph(2, scene::Interpolation::kLinear)); }
TEST(Mirror, GsphCubic) { check_mirror<1>(gsph(2, scene::Interpolation::kCubic)); }
TEST(Mirror, GsphWendland) {
  scene::Solver s = gsph(2, scene::Interpolation::kLinear);
  s.kernel = scene::Kernel::kWendlandC2;
  check_mirror<1>(s);
}
TEST(Mirror, Sph) {
  scene::Solver s;
  s.scheme = scene::Scheme::kSPH;
  check_mirror<1>(s);
}

}  // namespace
}  // namespace qdstar
