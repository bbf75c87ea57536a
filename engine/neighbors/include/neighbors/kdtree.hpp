// qdstar engine: k-d tree neighbour search with per-particle search radii and periodic axes.
// Build O(N log N) (median splits on the widest axis); a ball query costs O(log N + k), also on
// strongly clustered sets, since cells adapt to the particles. Each node keeps its largest search
// radius, so the "symmetric" query (|r_ij| < max(R_i, R_j)) is exact.
#pragma once
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numeric>
#include <vector>

#include "core/particles.hpp"
#include "neighbors/select.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace qdstar::neighbors {

/// Neighbour lists: the neighbours of i are index[begin(i) .. end(i)), sorted by particle index. The
/// lists of one tree leaf lie together in `index`; where each leaf's block lies depends on the build's
/// thread schedule, what each list holds does not. `index` is allocated without being written
/// (pages never written cost no memory) with some room to spare, so that the next build can reuse it.
struct NeighborList {
  std::vector<std::size_t> start;          ///< first entry of particle i's list in index
  std::vector<std::uint32_t> length;       ///< number of neighbours of particle i
  std::unique_ptr<std::uint32_t[]> index;  ///< the lists, `capacity` entries of which `entries` are used
  std::size_t capacity = 0, entries = 0;
  std::size_t begin(std::size_t i) const { return start[i]; }
  std::size_t end(std::size_t i) const { return start[i] + length[i]; }
  std::size_t count(std::size_t i) const { return length[i]; }
  /// Lists given whole (tests and small drivers): lists[i] are particle i's neighbours.
  void assign(const std::vector<std::vector<std::uint32_t>>& lists) {
    std::size_t total = 0;
    for (const auto& l : lists) total += l.size();
    reserve(total);
    start.resize(lists.size());
    length.resize(lists.size());
    entries = 0;
    for (std::size_t i = 0; i < lists.size(); ++i) {
      start[i] = entries;
      length[i] = static_cast<std::uint32_t>(lists[i].size());
      std::copy(lists[i].begin(), lists[i].end(), index.get() + entries);
      entries += lists[i].size();
    }
  }
  /// Room for at least `need` entries; a new block (contents dropped) when there is too little.
  void reserve(std::size_t need) {
    if (need <= capacity && index) return;
    capacity = need + need / 4 + 64;
    index = std::make_unique_for_overwrite<std::uint32_t[]>(capacity);
  }
};

template <int D>
class KdTree {
 public:
  static constexpr int kLeafSize = 16;

  /// radius[i]: the search radius of particle i (m).
  void build(const Particles<D>& p, const Domain<D>& dom, const std::vector<double>& radius) {
    dom_ = dom;
    for (int k = 0; k < D; ++k) period2_[k] = dom.box[k] > 0 ? 2.0 * dom.box[k] : std::numeric_limits<double>::infinity();
    const std::size_t n = p.size();
    order_.resize(n);
    std::iota(order_.begin(), order_.end(), 0u);
    for (int k = 0; k < D; ++k) xs_[k].resize(n);
    rs_.resize(n);
    index_bits_ = 1;
    while (index_bits_ < 32 && (std::size_t{1} << index_bits_) < n) ++index_bits_;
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
  /// particle of the tree leaves within reach of the leaf's box, are gathered once and sorted by index
  /// once (radix passes, select.hpp); each member
  /// keeps those within its own reach (a branch-free vectorised filter, select.hpp), so its list
  /// comes out sorted. One pass: each leaf claims its block of `out.index` as it finishes; when the
  /// block of the last build is too small, the pass has counted what it needs and runs once more.
  void lists(bool symmetric, NeighborList& out) const {
    const std::size_t n = order_.size();
    out.start.assign(n, 0);
    out.length.assign(n, 0);
    std::vector<std::uint32_t> leaves;
    for (std::uint32_t k = 0; k < nodes_.size(); ++k)
      if (nodes_[k].left == 0 && nodes_[k].end > nodes_[k].begin) leaves.push_back(k);
    for (int pass = 0; pass < 2; ++pass) {
      std::atomic<std::size_t> cursor{0};
      const std::size_t capacity = out.index ? out.capacity : 0;
#pragma omp parallel
      {
        Candidates c;
        std::vector<std::uint32_t> block;
#pragma omp for schedule(dynamic, 8)
        for (std::size_t l = 0; l < leaves.size(); ++l) {
          const Node& leaf = nodes_[leaves[l]];
          leaf_candidates(leaf, symmetric, c);
          const std::size_t members = leaf.end - leaf.begin, m = c.size();
          block.resize(members * m);
          std::size_t used = 0;
          for (std::uint32_t s = leaf.begin; s < leaf.end; ++s) {
            double xi[D];
            for (int k = 0; k < D; ++k) xi[k] = xs_[k][s];
            detail::select_within(c.view(dom_), xi, rs_[s], symmetric, c.keep.data());
            c.keep[c.self[s - leaf.begin]] = 0;  // not its own neighbour
            const std::size_t count = detail::compact(c.id.data(), c.keep.data(), m, block.data() + used);
            out.length[order_[s]] = static_cast<std::uint32_t>(count);
            used += count;
          }
          const std::size_t base = cursor.fetch_add(used, std::memory_order_relaxed);
          if (base + used > capacity) continue;  // counted; the next pass writes it
          std::copy(block.begin(), block.begin() + static_cast<std::ptrdiff_t>(used), out.index.get() + base);
          for (std::uint32_t s = leaf.begin, at = 0; s < leaf.end; ++s) {
            const std::uint32_t i = order_[s];
            out.start[i] = base + at;
            at += out.length[i];
          }
        }
      }
      out.entries = cursor.load();
      if (out.entries <= capacity) return;
      out.reserve(out.entries);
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
    std::vector<std::uint32_t> id;         ///< particle index
    std::array<std::vector<double>, D> x;  ///< wrapped position, m
    std::vector<double> r;                 ///< search radius, m
    std::vector<std::uint8_t> keep;        ///< select_within()'s verdict
    std::vector<std::uint64_t> key;        ///< particle index << 32 | tree position
    std::vector<std::uint64_t> tmp;        ///< scratch of the sort
    std::vector<std::uint32_t> self;       ///< self[s - leaf.begin]: where member s is among the candidates
    std::size_t size() const { return id.size(); }
    detail::CandidateView view(const Domain<D>& dom) const {
      detail::CandidateView v;
      v.dim = D;
      for (int k = 0; k < D; ++k) { v.x[k] = x[k].data(); v.box[k] = dom.box[k]; }
      v.r = r.data();
      v.size = size();
      return v;
    }
  };

  /// The particles of every tree leaf that some member of `leaf` may reach (box within max(R_leaf,
  /// R_node) of the leaf's box, R_leaf its largest radius; a margin of 1e-12 covers the rounding of
  /// the box distance), sorted by particle index.
  template <class Leaf>
  void leaf_candidates(const Leaf& leaf, bool symmetric, Candidates& c) const {
    std::size_t m = 0;  // candidates so far (key[0..m))
    std::uint32_t stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& nd = nodes_[stack[--top]];
      const double reach = symmetric ? std::max(leaf.rmax, nd.rmax) : leaf.rmax;
      if (box_box_dist2(leaf, nd) >= (1.0 + 1e-12) * reach * reach) continue;
      if (nd.left == 0) {
        if (c.key.size() < m + kLeafSize) c.key.resize(2 * (m + kLeafSize));
        for (std::uint32_t s = nd.begin; s < nd.end; ++s) c.key[m++] = static_cast<std::uint64_t>(order_[s]) << 32 | s;
      } else {
        stack[top++] = nd.left;
        stack[top++] = nd.left + 1;
      }
    }
    // Radix passes pay for their histograms from a few hundred candidates on (3D); fewer are sorted
    // by comparison (1D, small sets).
    if (m < 256) {
      std::sort(c.key.begin(), c.key.begin() + static_cast<std::ptrdiff_t>(m));
    } else {
      c.tmp.resize(m);
      detail::sort_by_index(c.key.data(), c.tmp.data(), m, index_bits_);
    }
    c.id.resize(m);
    c.r.resize(m);
    c.keep.resize(m);
    c.self.resize(leaf.end - leaf.begin);
    for (int k = 0; k < D; ++k) c.x[k].resize(m);
    for (std::size_t q = 0; q < m; ++q) {
      const auto s = static_cast<std::uint32_t>(c.key[q] & 0xffffffffu);
      c.id[q] = static_cast<std::uint32_t>(c.key[q] >> 32);
      c.r[q] = rs_[s];
      for (int k = 0; k < D; ++k) c.x[k][q] = xs_[k][s];
      if (s >= leaf.begin && s < leaf.end) c.self[s - leaf.begin] = static_cast<std::uint32_t>(q);
    }
  }

  /// Squared distance between two boxes (0 if they overlap), nearest periodic images: per axis the
  /// gap is |c_a - c_b| folded into [0, L/2] (L the period) less both half-widths. Branch-free.
  template <class A, class B>
  double box_box_dist2(const A& a, const B& b) const {
    double d2 = 0;
    for (int k = 0; k < D; ++k) {
      double d = std::abs((a.lo[k] + a.hi[k]) - (b.lo[k] + b.hi[k]));  // twice the centre distance
      d = std::min(d, period2_[k] - d);
      const double g = std::max(0.0, 0.5 * (d - (a.hi[k] - a.lo[k]) - (b.hi[k] - b.lo[k])));
      d2 += g * g;
    }
    return d2;
  }

  struct Node {
    Vec<D> lo, hi;
    double rmax = 0;
    std::uint32_t begin = 0, end = 0;
    std::uint32_t left = 0;  ///< index of the left child (right = left + 1); 0 for a leaf
  };

  /// Squared distance from x to a node's box (0 inside), nearest periodic image; branch-free as
  /// box_box_dist2.
  double box_dist2(const Vec<D>& x, const Node& nd) const {
    double d2 = 0;
    for (int k = 0; k < D; ++k) {
      double d = std::abs(2.0 * x[k] - (nd.lo[k] + nd.hi[k]));
      d = std::min(d, period2_[k] - d);
      const double g = std::max(0.0, 0.5 * (d - (nd.hi[k] - nd.lo[k])));
      d2 += g * g;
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
  int index_bits_ = 1;  ///< bits of the largest particle index
  Vec<D> period2_{};  ///< twice the period of each axis, m; infinite on an open axis
};

}  // namespace qdstar::neighbors
