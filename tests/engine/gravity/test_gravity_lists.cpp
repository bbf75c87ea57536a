// The vectorised walk (engine/gravity/interactions.cpp) against the direct sum: force and potential
// errors on uniform and Plummer sets for several leaf and group sizes (at n >=
// 2^17 also the parallel build), and the softened short-range part, pairs within 3 h_ij, exact to rounding.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "gravity/gravity.hpp"

namespace qg = qdstar::gravity;

namespace {

qg::PointSet sample(std::size_t n, bool plummer, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  qg::PointSet s;
  while (s.size() < n) {
    double r, rho;
    if (plummer) {
      r = 1.0 / std::sqrt(std::pow(u(rng), -2.0 / 3.0) - 1.0);
      if (r > 20) continue;
      rho = 3.0 / (4 * std::numbers::pi) * std::pow(1 + r * r, -2.5);
    } else {
      r = std::cbrt(u(rng));
      rho = 3.0 / (4 * std::numbers::pi);
    }
    const double ct = 2 * u(rng) - 1, ph = 2 * std::numbers::pi * u(rng), st = std::sqrt(1 - ct * ct);
    s.x[0].push_back(r * st * std::cos(ph)); s.x[1].push_back(r * st * std::sin(ph)); s.x[2].push_back(r * ct);
    s.m.push_back(1.0 / static_cast<double>(n));
    s.h.push_back(std::cbrt(1.0 / (static_cast<double>(n) * rho)));
  }
  return s;
}

struct Errors {
  std::vector<double> a, phi;  ///< relative errors of |a| (vector difference) and of phi, sorted
};

qg::Field direct(const qg::PointSet& s, const qg::Options& opt) {
  std::vector<std::int64_t> self(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) self[i] = static_cast<std::int64_t>(i);
  qg::Field fd;
  qg::direct_sum(s, s, &self, opt, fd);
  return fd;
}

Errors against_direct(const qg::PointSet& s, const qg::Options& opt, const qg::Field& fd) {
  qg::Tree t;
  t.build(s, opt.leaf_size);
  qg::Field ft;
  t.field_at_sources(opt, ft);
  Errors e;
  for (std::size_t i = 0; i < s.size(); ++i) {
    double d2 = 0, a2 = 0;
    for (int k = 0; k < 3; ++k) {
      d2 += (ft.a[k][i] - fd.a[k][i]) * (ft.a[k][i] - fd.a[k][i]);
      a2 += fd.a[k][i] * fd.a[k][i];
    }
    e.a.push_back(std::sqrt(d2 / a2));
    e.phi.push_back(std::abs(ft.phi[i] - fd.phi[i]) / std::abs(fd.phi[i]));
  }
  std::sort(e.a.begin(), e.a.end());
  std::sort(e.phi.begin(), e.phi.end());
  return e;
}

double pct(const std::vector<double>& e, double p) { return e[static_cast<std::size_t>(p * static_cast<double>(e.size() - 1))]; }

}  // namespace

TEST(GroupWalk, AgreesWithDirectSumForLeafAndGroupSizes) {
  // The stated accuracy (99th percentile force error <= 1e-3) at the default opening criteria, for
  // any leaf and group size; the potential to 1e-4 (99th percentile). Serial build (n < 2^17).
  for (const bool plummer : {false, true}) {
    const auto s = sample(10000, plummer, plummer ? 21 : 22);
    qg::Options def;
    def.G = 1;
    const qg::Field fd = direct(s, def);
    for (const int leaf : {4, 8, 16})
      for (const int group : {1, 16, 64, 256}) {
        qg::Options opt;
        opt.G = 1;
        opt.leaf_size = leaf;
        opt.group_size = group;
        const Errors e = against_direct(s, opt, fd);
        std::printf("%-7s leaf %2d group %3d: force median %.2e p99 %.2e max %.2e; phi p99 %.2e max %.2e\n",
                    plummer ? "plummer" : "uniform", leaf, group, pct(e.a, 0.5), pct(e.a, 0.99), e.a.back(),
                    pct(e.phi, 0.99), e.phi.back());
        EXPECT_LT(pct(e.a, 0.99), 1e-3) << leaf << " " << group;
        EXPECT_LT(pct(e.phi, 0.99), 1e-4) << leaf << " " << group;
      }
  }
}

TEST(GroupWalk, SoftenedShortRangeMatchesDirectSum) {
  // theta = 0 opens every node: the walk is all particle pairs, split into the Newtonian point-mass
  // loop and the softened loop; separations from 0 to ~6 h_ij (both sides of the support 3 h_ij),
  // softening lengths varying by 4x, and two coincident particles. Agreement to rounding.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  qg::PointSet s;
  for (int i = 0; i < 600; ++i) {
    for (int k = 0; k < 3; ++k) s.x[k].push_back(u(rng));
    s.m.push_back(0.5 + u(rng));
    s.h.push_back(0.03 + 0.09 * u(rng));
  }
  for (int k = 0; k < 3; ++k) s.x[k].push_back(s.x[k][7]);  // coincident with particle 7
  s.m.push_back(1.0);
  s.h.push_back(0.05);
  qg::Options opt;
  opt.G = 1;
  opt.theta = 0;
  opt.alpha = 0;
  for (const int group : {1, 8, 64}) {
    opt.leaf_size = 8;
    opt.group_size = group;
    const Errors e = against_direct(s, opt, direct(s, opt));
    EXPECT_LT(e.a.back(), 1e-12) << group;
    EXPECT_LT(e.phi.back(), 1e-12) << group;
  }
}

TEST(GroupWalk, SoftenedPairAtAndAcrossTheSupport) {
  // Two particles at r / h_ij from 0.05 to 4: the softened loop's one form (h_e = max(h_ij, r/3))
  // gives the softened law (SofteningSeries) inside and exactly Newtonian 1/r^2, 1/r outside.
  for (const double q : {0.05, 0.5, 1.5, 2.9, 3.0, 3.1, 4.0}) {
    qg::PointSet s;
    s.resize(2);
    s.x[0] = {0.0, q * 0.75};
    s.x[1] = {0.0, 0.0};
    s.x[2] = {0.0, 0.0};
    s.m = {1.0, 2.0};
    s.h = {0.5, 1.0};  // h_ij = 0.75
    qg::Options opt;
    opt.G = 1;
    qg::Tree t;
    t.build(s, opt.leaf_size);
    qg::Field ft, fd;
    t.field_at_sources(opt, ft);
    std::vector<std::int64_t> self{0, 1};
    qg::direct_sum(s, s, &self, opt, fd);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(ft.a[0][i], fd.a[0][i], 1e-13 * std::abs(fd.a[0][i])) << q;
      EXPECT_NEAR(ft.phi[i], fd.phi[i], 1e-13 * std::abs(fd.phi[i])) << q;
    }
    if (q > 3) {
      EXPECT_NEAR(ft.a[0][0], 2.0 / (0.75 * q * 0.75 * q), 1e-13) << q;
    }
  }
}

TEST(GroupWalk, ParallelBuildAgreesWithDirectSum) {
  // n >= 2^17: the tree's subtrees are built in parallel and joined (build.cpp). Plummer with a few
  // isolated outliers, which make leaves among the top levels; direct sum on 400 random targets and on
  // the outliers.
  auto s = sample(140000, true, 31);
  for (int k = 0; k < 6; ++k) {  // isolated outliers: leaves among the top levels
    s.x[0].push_back(40.0 + 7 * k); s.x[1].push_back(-30.0 * (k % 2)); s.x[2].push_back(5.0 * k);
    s.m.push_back(0.01); s.h.push_back(0.5);
  }
  const std::size_t n = s.size();
  qg::Options opt;
  opt.G = 1;
  qg::Tree t;
  t.build(s, opt.leaf_size);
  qg::Field ft;
  t.field_at_sources(opt, ft);
  std::mt19937_64 rng(8);
  qg::PointSet tg;
  std::vector<std::int64_t> self;
  std::vector<std::size_t> pick;
  for (int k = 0; k < 400; ++k) pick.push_back(static_cast<std::size_t>(rng() % n));
  for (std::size_t i = n - 6; i < n; ++i) pick.push_back(i);
  for (const std::size_t i : pick) {
    for (int k = 0; k < 3; ++k) tg.x[k].push_back(s.x[k][i]);
    tg.m.push_back(s.m[i]);
    tg.h.push_back(s.h[i]);
    self.push_back(static_cast<std::int64_t>(i));
  }
  qg::Field fd;
  qg::direct_sum(s, tg, &self, opt, fd);
  std::vector<double> e, ep;
  for (std::size_t k = 0; k < pick.size(); ++k) {
    double d2 = 0, a2 = 0;
    for (int c = 0; c < 3; ++c) {
      d2 += (ft.a[c][pick[k]] - fd.a[c][k]) * (ft.a[c][pick[k]] - fd.a[c][k]);
      a2 += fd.a[c][k] * fd.a[c][k];
    }
    e.push_back(std::sqrt(d2 / a2));
    ep.push_back(std::abs(ft.phi[pick[k]] - fd.phi[k]) / std::abs(fd.phi[k]));
  }
  std::sort(e.begin(), e.end());
  std::sort(ep.begin(), ep.end());
  EXPECT_LT(pct(e, 0.99), 1e-3);
  EXPECT_LT(pct(ep, 0.99), 1e-4);
}
