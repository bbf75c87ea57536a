// Neighbour search against brute force: uniform and strongly clustered sets, gather and symmetric
// queries, open and periodic axes.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#ifdef _OPENMP
#include <omp.h>
#endif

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
  NeighborList nl;
  // A first build with smaller radii leaves too small a block: the second build must count, grow
  // the block and fill it again (NeighborList::reserve), with nothing left of the first.
  std::vector<double> small = radius;
  for (double& r : small) r *= 0.5;
  tree.build(p, dom, small);
  tree.lists(symmetric, nl);
  const std::size_t first_capacity = nl.capacity;
  tree.build(p, dom, radius);
  tree.lists(symmetric, nl);
  EXPECT_GT(nl.capacity, first_capacity);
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
    const std::vector<std::uint32_t> got(nl.index.get() + nl.begin(i), nl.index.get() + nl.end(i));
    ASSERT_EQ(got, expect) << "particle " << i;
    total += expect.size();
  }
  EXPECT_GT(total, p.size());  // the test must exercise non-trivial lists
  EXPECT_EQ(nl.entries, total);
  EXPECT_LE(nl.entries, nl.capacity);
}

// The lists' contents do not depend on the thread count (only where each leaf's block lies does).
TEST(KdTree, ListsIndependentOfThreads) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  Particles<3> p;
  Domain<3> dom;
  dom.box = {1.0, 1.0, 0.0};
  std::vector<double> radius;
  for (int i = 0; i < 4000; ++i) {
    p.push(Vec<3>{uni(rng), uni(rng), uni(rng)}, Vec<3>{}, 1.0, 1.0, 1.0, 0.01, 0);
    radius.push_back(0.05 * (0.5 + uni(rng)));
  }
  KdTree<3> tree;
  tree.build(p, dom, radius);
  auto collect = [&](int threads) {
    NeighborList nl;
#ifdef _OPENMP
    const int before = omp_get_max_threads();
    omp_set_num_threads(threads);
#endif
    tree.lists(true, nl);
#ifdef _OPENMP
    omp_set_num_threads(before);
#endif
    std::vector<std::vector<std::uint32_t>> out(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) out[i].assign(nl.index.get() + nl.begin(i), nl.index.get() + nl.end(i));
    return out;
  };
  const auto one = collect(1), two = collect(2), three = collect(3);
  EXPECT_EQ(one, two);
  EXPECT_EQ(one, three);
}

// The radix sort of the candidates orders by the particle index (upper 32 bits) and keeps the lower.
TEST(KdTree, RadixSortByIndex) {
  std::mt19937_64 rng(9);
  for (int bits : {1, 7, 11, 12, 22, 32}) {
    const std::uint64_t range = bits == 32 ? 0xffffffffull : (std::uint64_t{1} << bits) - 1;
    std::uniform_int_distribution<std::uint64_t> idx(0, range);
    std::vector<std::uint64_t> key(777), tmp(777);
    for (std::size_t m = 0; m < key.size(); ++m) key[m] = idx(rng) << 32 | m;
    std::vector<std::uint64_t> expect = key;
    std::stable_sort(expect.begin(), expect.end(), [](std::uint64_t a, std::uint64_t b) { return (a >> 32) < (b >> 32); });
    detail::sort_by_index(key.data(), tmp.data(), key.size(), bits);
    EXPECT_EQ(key, expect) << bits << " bits";
  }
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
