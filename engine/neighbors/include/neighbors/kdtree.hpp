// qdstar engine: k-d tree neighbour search with per-particle search radii and periodic axes.
// Build O(N log N) (median splits on the widest axis); a ball query costs O(log N + k), also on
// strongly clustered sets, since cells adapt to the particles. Each node keeps its largest search
// radius, so the "symmetric" query (|r_ij| < max(R_i, R_j)) is exact.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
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

  /// The neighbour lists of every particle, j != i with |x_i - x_j| < R_i (gather) or < max(R_i, R_j)
  /// (symmetric), each sorted by index. One walk per leaf (group walk): the leaf's candidates, every
  /// particle within reach of the leaf's box, are gathered once and sorted by index once, and each
  /// member keeps those within its own reach, so its list comes out sorted. Two passes (count, then
  /// fill in place) so that the lists are held once: they are the largest array in 3D.
  void lists(bool symmetric, NeighborList& out) const {
    const std::size_t n = order_.size();
    out.offset.assign(n + 1, 0);
    std::vector<std::uint32_t> leaves;
    for (std::uint32_t k = 0; k < nodes_.size(); ++k)
      if (nodes_[k].left == 0 && nodes_[k].end > nodes_[k].begin) leaves.push_back(k);
    for (int pass = 0; pass < 2; ++pass) {
      if (pass == 1) {
        for (std::size_t i = 0; i < n; ++i) out.offset[i + 1] += out.offset[i];
        out.index.resize(out.offset[n]);
        out.index.shrink_to_fit();
      }
#pragma omp parallel
      {
        Candidates c;
#pragma omp for schedule(dynamic, 8)
        for (std::size_t l = 0; l < leaves.size(); ++l) {
          const Node& leaf = nodes_[leaves[l]];
          leaf_candidates(leaf, symmetric, pass == 1, c);
          for (std::uint32_t s = leaf.begin; s < leaf.end; ++s) {
            const std::uint32_t i = order_[s];
            const std::size_t count = c.select(xs_, rs_[s], s, symmetric, dom_);
            if (pass == 0) {
              out.offset[i + 1] = count;
            } else {
              std::uint32_t* dst = out.index.data() + out.offset[i];
              for (std::size_t m = 0, k = 0; m < c.size() && k < count; ++m)
                if (c.keep[m]) dst[k++] = c.id[m];
            }
          }
        }
      }
    }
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
  /// A leaf's candidate neighbours, copied into contiguous arrays so that the distance test of each
  /// member runs as one branch-free (vectorisable) loop.
  struct Candidates {
    std::vector<std::uint32_t> pos, id;    ///< tree position, particle index
    std::array<std::vector<double>, D> x;  ///< wrapped position, m
    std::vector<double> r;                 ///< search radius, m
    std::vector<unsigned char> keep;       ///< select()'s verdict
    std::vector<std::uint64_t> key;
    std::size_t size() const { return pos.size(); }
    /// Marks keep[m] for the candidates within reach of the member at tree position s (radius rs)
    /// and returns how many: |x_s - x_m| < rs (gather) or < max(rs, r_m) (symmetric), m != s.
    std::size_t select(const std::array<std::vector<double>, D>& xs, double rs, std::uint32_t s, bool symmetric,
                       const Domain<D>& dom) {
      const std::size_t m_end = size();
      keep.resize(m_end);
      double xi[D], box[D];
      const double* xp[D];
      for (int k = 0; k < D; ++k) { xi[k] = xs[k][s]; box[k] = dom.box[k]; xp[k] = x[k].data(); }
      std::size_t count = 0;
      const std::uint32_t* pp = pos.data();
      const double* rp = r.data();
      unsigned char* kp = keep.data();
#pragma omp simd reduction(+ : count)
      for (std::size_t m = 0; m < m_end; ++m) {
        double r2 = 0;
        for (int k = 0; k < D; ++k) {
          double d = std::abs(xi[k] - xp[k][m]);
          // Nearest periodic image: the same |d| as folding d by one box length.
          if (box[k] > 0) d = std::min(d, box[k] - d);
          r2 += d * d;
        }
        const double rr = symmetric ? std::max(rs, rp[m]) : rs;
        const bool in = r2 < rr * rr && pp[m] != s;
        kp[m] = in ? 1 : 0;
        count += in ? 1 : 0;
      }
      return count;
    }
  };

  /// Every particle that some member of `leaf` may have as a neighbour (within max(R_leaf, R_j) of
  /// the leaf's box, R_leaf its largest radius); sorted by particle index when `sorted`.
  template <class Leaf>
  void leaf_candidates(const Leaf& leaf, bool symmetric, bool sorted, Candidates& c) const {
    c.key.clear();
    std::uint32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& nd = nodes_[stack[--top]];
      const double reach = symmetric ? std::max(leaf.rmax, nd.rmax) : leaf.rmax;
      if (box_box_dist2(leaf, nd) >= reach * reach) continue;
      if (nd.left == 0) {
        for (std::uint32_t s = nd.begin; s < nd.end; ++s)
          c.key.push_back(static_cast<std::uint64_t>(order_[s]) << 32 | s);
      } else {
        stack[top++] = nd.left;
        stack[top++] = nd.left + 1;
      }
    }
    if (sorted) std::sort(c.key.begin(), c.key.end());
    const std::size_t m = c.key.size();
    c.pos.resize(m);
    c.id.resize(m);
    c.r.resize(m);
    for (int k = 0; k < D; ++k) c.x[k].resize(m);
    for (std::size_t q = 0; q < m; ++q) {
      const auto s = static_cast<std::uint32_t>(c.key[q] & 0xffffffffu);
      c.pos[q] = s;
      c.id[q] = static_cast<std::uint32_t>(c.key[q] >> 32);
      c.r[q] = rs_[s];
      for (int k = 0; k < D; ++k) c.x[k][q] = xs_[k][s];
    }
  }

  /// Squared distance between two boxes (0 if they overlap), nearest periodic images.
  template <class A, class B>
  double box_box_dist2(const A& a, const B& b) const {
    double d2 = 0;
    for (int k = 0; k < D; ++k) {
      auto gap = [&](double shift) { return std::max({0.0, b.lo[k] + shift - a.hi[k], a.lo[k] - (b.hi[k] + shift)}); };
      double d = gap(0.0);
      if (dom_.box[k] > 0 && d > 0) d = std::min({d, gap(dom_.box[k]), gap(-dom_.box[k])});
      d2 += d * d;
    }
    return d2;
  }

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

}  // namespace qdstar::neighbors
