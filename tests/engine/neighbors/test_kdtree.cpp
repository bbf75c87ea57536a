// Neighbour search against brute force: uniform and strongly clustered sets, gather and symmetric
// queries, open and periodic axes.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "neighbors/kdtree.hpp"

namespace qdstar::neighbors {
namespace {

template <int D>
void check_against_brute_force(bool clustered, bool periodic, bool symmetric) {
  std::mt19937_64 rng(42 + D * 7 + clustered * 3 + periodic);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> gauss(0.5, 0.01);
  Particles<D> p;
  Domain<D> dom;
  if (periodic)
    for (int k = 0; k < D; ++k) dom.box[k] = 1.0;
  const int n = 3000;
  std::vector<double> radius;
  for (int i = 0; i < n; ++i) {
    Vec<D> x;
    // Clustered: 90% of the particles in a clump 100 times denser than the rest.
    const bool in_clump = clustered && i % 10 != 0;
    for (int k = 0; k < D; ++k) x[k] = in_clump ? std::clamp(gauss(rng), 0.0, 0.999) : uni(rng);
    p.push(x, Vec<D>{}, 1.0, 1.0, 1.0, 0.01, 0);
    radius.push_back((in_clump ? 0.003 : 0.08) * (0.5 + uni(rng)));
  }
  KdTree<D> tree;
  tree.build(p, dom, radius);
  NeighborList nl;
  tree.lists(symmetric, nl);
  std::size_t total = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    std::vector<std::uint32_t> expect;
    for (std::size_t j = 0; j < p.size(); ++j) {
      if (j == i) continue;
      const Vec<D> d = dom.separation(p.pos(i), p.pos(j));
      double r2 = 0;
      for (int k = 0; k < D; ++k) r2 += d[k] * d[k];
      const double R = symmetric ? std::max(radius[i], radius[j]) : radius[i];
      if (r2 < R * R) expect.push_back(static_cast<std::uint32_t>(j));
    }
    const std::vector<std::uint32_t> got(nl.index.begin() + static_cast<std::ptrdiff_t>(nl.offset[i]),
                                         nl.index.begin() + static_cast<std::ptrdiff_t>(nl.offset[i + 1]));
    ASSERT_EQ(got, expect) << "particle " << i;
    total += expect.size();
  }
  EXPECT_GT(total, p.size());  // the test must exercise non-trivial lists
}

TEST(KdTree, Uniform1DGather) { check_against_brute_force<1>(false, false, false); }
TEST(KdTree, Uniform2DSymmetricPeriodic) { check_against_brute_force<2>(false, true, true); }
TEST(KdTree, Uniform3DSymmetric) { check_against_brute_force<3>(false, false, true); }
TEST(KdTree, Clustered3DSymmetricPeriodic) { check_against_brute_force<3>(true, true, true); }
TEST(KdTree, Clustered2DGather) { check_against_brute_force<2>(true, false, false); }
TEST(KdTree, Clustered1DSymmetricPeriodic) { check_against_brute_force<1>(true, true, true); }

TEST(Domain, MinimumImageAndWrap) {
  Domain<2> d;
  d.box = {1.0, 0.0};
  const auto s = d.separation(Vec<2>{0.95, 0.95}, Vec<2>{0.05, 0.05});
  EXPECT_NEAR(s[0], -0.1, 1e-15);
  EXPECT_NEAR(s[1], 0.9, 1e-15);  // open axis: no image
  EXPECT_NEAR(d.wrap(0, 1.25), 0.25, 1e-15);
  EXPECT_NEAR(d.wrap(0, -0.25), 0.75, 1e-15);
  EXPECT_EQ(d.wrap(1, -0.25), -0.25);
}

}  // namespace
}  // namespace qdstar::neighbors
