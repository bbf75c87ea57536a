// qdstar engine: k-d tree neighbour search with per-particle search radii and periodic axes.
// Build O(N log N) (median splits on the widest axis); a ball query costs O(log N + k), also on
// strongly clustered sets, since cells adapt to the particles. Each node keeps its largest search
// radius, so the "symmetric" query (|r_ij| < max(R_i, R_j)) is exact.
#pragma once
#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

#include "core/particles.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace qdstar::neighbors {

/// Compressed neighbour lists: the neighbours of i are index[offset[i] .. offset[i+1]).
struct NeighborList {
  std::vector<std::size_t> offset;
  std::vector<std::uint32_t> index;
  std::size_t count(std::size_t i) const { return offset[i + 1] - offset[i]; }
};

template <int D>
class KdTree {
 public:
  static constexpr int kLeafSize = 12;

  /// radius[i]: the search radius of particle i (m).
  void build(const Particles<D>& p, const Domain<D>& dom, const std::vector<double>& radius) {
    dom_ = dom;
    const std::size_t n = p.size();
    order_.resize(n);
    std::iota(order_.begin(), order_.end(), 0u);
    for (int k = 0; k < D; ++k) xs_[k].resize(n);
    rs_.resize(n);
    nodes_.clear();
    nodes_.reserve(2 * (n / kLeafSize + 1) + 1);
    for (int k = 0; k < D; ++k)
      for (std::size_t i = 0; i < n; ++i) xs_[k][i] = dom.wrap(k, p.x[k][i]);
    if (n == 0) return;
    build_node(0, static_cast<std::uint32_t>(n), radius);
    // Store coordinates and radii in tree order for cache-friendly leaf scans.
    std::array<std::vector<double>, D> sorted;
    for (int k = 0; k < D; ++k) {
      sorted[k].resize(n);
      for (std::size_t i = 0; i < n; ++i) sorted[k][i] = xs_[k][order_[i]];
    }
    xs_ = std::move(sorted);
    for (std::size_t i = 0; i < n; ++i) rs_[i] = radius[order_[i]];
  }

  /// Calls f(j, r2) for every particle j with |x - x_j| < R (gather) or < max(R, R_j) (symmetric).
  template <class F>
  void query(const Vec<D>& x, double R, bool symmetric, F&& f) const {
    if (nodes_.empty()) return;
    Vec<D> xw;
    for (int k = 0; k < D; ++k) xw[k] = dom_.wrap(k, x[k]);
    std::uint32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& nd = nodes_[stack[--top]];
      const double reach = symmetric ? std::max(R, nd.rmax) : R;
      if (box_dist2(xw, nd) >= reach * reach) continue;
      if (nd.left == 0) {
        for (std::uint32_t s = nd.begin; s < nd.end; ++s) {
          double r2 = 0;
          for (int k = 0; k < D; ++k) {
            double d = xw[k] - xs_[k][s];
            if (dom_.box[k] > 0) {
              if (d > 0.5 * dom_.box[k]) d -= dom_.box[k];
              else if (d < -0.5 * dom_.box[k]) d += dom_.box[k];
            }
            r2 += d * d;
          }
          const double rr = symmetric ? std::max(R, rs_[s]) : R;
          if (r2 < rr * rr) f(order_[s], r2);
        }
      } else {
        stack[top++] = nd.left;
        stack[top++] = nd.left + 1;
      }
    }
  }

 private:
  struct Node {
    Vec<D> lo, hi;
    double rmax = 0;
    std::uint32_t begin = 0, end = 0;
    std::uint32_t left = 0;  ///< index of the left child (right = left + 1); 0 for a leaf
  };

  double box_dist2(const Vec<D>& x, const Node& nd) const {
    double d2 = 0;
    for (int k = 0; k < D; ++k) {
      double d = 0;
      if (x[k] < nd.lo[k]) d = nd.lo[k] - x[k];
      else if (x[k] > nd.hi[k]) d = x[k] - nd.hi[k];
      if (dom_.box[k] > 0 && d > 0) {
        // The nearest periodic image of the interval.
        const double alt = x[k] < nd.lo[k] ? (x[k] + dom_.box[k]) - nd.hi[k]
                                           : nd.lo[k] - (x[k] - dom_.box[k]);
        d = std::min(d, std::max(0.0, alt));
      }
      d2 += d * d;
    }
    return d2;
  }

  void build_node(std::uint32_t begin, std::uint32_t end, const std::vector<double>& radius) {
    // Iterative with an explicit work list to avoid deep recursion.
    struct Work { std::uint32_t node, begin, end; };
    nodes_.push_back(Node{});
    std::vector<Work> work{{0, begin, end}};
    while (!work.empty()) {
      const Work w = work.back();
      work.pop_back();
      Node nd;
      nd.begin = w.begin;
      nd.end = w.end;
      for (int k = 0; k < D; ++k) { nd.lo[k] = 1e300; nd.hi[k] = -1e300; }
      for (std::uint32_t s = w.begin; s < w.end; ++s) {
        const std::uint32_t i = order_[s];
        for (int k = 0; k < D; ++k) {
          nd.lo[k] = std::min(nd.lo[k], xs_[k][i]);
          nd.hi[k] = std::max(nd.hi[k], xs_[k][i]);
        }
        nd.rmax = std::max(nd.rmax, radius[i]);
      }
      if (w.end - w.begin > kLeafSize) {
        int axis = 0;
        for (int k = 1; k < D; ++k)
          if (nd.hi[k] - nd.lo[k] > nd.hi[axis] - nd.lo[axis]) axis = k;
        const std::uint32_t mid = w.begin + (w.end - w.begin) / 2;
        const auto& xa = xs_[axis];
        std::nth_element(order_.begin() + w.begin, order_.begin() + mid, order_.begin() + w.end,
                         [&xa](std::uint32_t a, std::uint32_t b) { return xa[a] < xa[b]; });
        nd.left = static_cast<std::uint32_t>(nodes_.size());
        nodes_.push_back(Node{});
        nodes_.push_back(Node{});
        work.push_back({nd.left, w.begin, mid});
        work.push_back({nd.left + 1, mid, w.end});
      }
      nodes_[w.node] = nd;
    }
  }

  Domain<D> dom_;
  std::vector<Node> nodes_;
  std::vector<std::uint32_t> order_;
  std::array<std::vector<double>, D> xs_;
  std::vector<double> rs_;
};

/// Build the neighbour lists of all particles (excluding i itself), in parallel, sorted. Two passes
/// (count, then fill in place) so that the lists are held once: they are the largest array in 3D.
template <int D>
void build_lists(const KdTree<D>& tree, const Particles<D>& p, const std::vector<double>& radius,
                 bool symmetric, NeighborList& out) {
  const std::size_t n = p.size();
  out.offset.assign(n + 1, 0);
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t count = 0;
    tree.query(p.pos(i), radius[i], symmetric, [&](std::uint32_t j, double) { count += j != i; });
    out.offset[i + 1] = count;
  }
  for (std::size_t i = 0; i < n; ++i) out.offset[i + 1] += out.offset[i];
  out.index.resize(out.offset[n]);
  out.index.shrink_to_fit();
#pragma omp parallel for schedule(dynamic, 256)
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t* dst = out.index.data() + out.offset[i];
    std::size_t k = 0;
    tree.query(p.pos(i), radius[i], symmetric, [&](std::uint32_t j, double) {
      if (j != i) dst[k++] = j;
    });
    std::sort(dst, dst + k);
  }
}

}  // namespace qdstar::neighbors
