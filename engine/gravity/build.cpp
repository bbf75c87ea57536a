// qdstar engine: building the gravity tree (gravity.hpp). Recursive split at the midpoint of the
// longest side of the bounding box, positions partitioned in place (contiguous scans); below the top
// levels the subtrees are built in parallel, each into its own node array, then joined. Moments about
// each node's centre of mass: leaves from their particles, parents from their children (the parallel-
// axis shift of the traceless quadrupole), b_max exactly from the members.
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "gravity/gravity.hpp"

namespace qdstar::gravity {
namespace {

/// Positions and source indices in tree order while they are partitioned.
struct Work {
  std::array<double*, 3> x;
  std::uint32_t* ord;
  std::uint32_t leaf;
  std::uint32_t pending_below;  ///< nodes with at most this many members are left to a subtree (0: none)
};

void swap_entries(const Work& w, std::uint32_t a, std::uint32_t b) {
  for (int k = 0; k < 3; ++k) std::swap(w.x[k][a], w.x[k][b]);
  std::swap(w.ord[a], w.ord[b]);
}

/// Partitions [b, e) at x[axis] < mid; returns the cut. Degenerate cuts halve by count (nth_element).
std::uint32_t split(const Work& w, std::uint32_t b, std::uint32_t e, int axis, double mid) {
  const double* xa = w.x[axis];
  std::uint32_t i = b, j = e;
  while (true) {
    while (i < j && xa[i] < mid) ++i;
    while (i < j && !(xa[j - 1] < mid)) --j;
    if (i >= j) break;
    swap_entries(w, i, j - 1);
  }
  if (i != b && i != e) return i;
  // Coincident points (zero extent) or a degenerate split: halve by count instead.
  std::vector<std::uint32_t> idx(e - b);
  std::iota(idx.begin(), idx.end(), b);
  const auto half = idx.begin() + (e - b) / 2;
  std::nth_element(idx.begin(), half, idx.end(), [&](std::uint32_t p, std::uint32_t q) { return xa[p] < xa[q]; });
  std::array<std::vector<double>, 3> xs;
  std::vector<std::uint32_t> os(e - b);
  for (int k = 0; k < 3; ++k) xs[k].resize(e - b);
  for (std::size_t s = 0; s < idx.size(); ++s) {
    for (int k = 0; k < 3; ++k) xs[k][s] = w.x[k][idx[s]];
    os[s] = w.ord[idx[s]];
  }
  for (std::size_t s = 0; s < idx.size(); ++s) {
    for (int k = 0; k < 3; ++k) w.x[k][b + s] = xs[k][s];
    w.ord[b + s] = os[s];
  }
  return b + (e - b) / 2;
}

/// Builds the subtree of [b, e) into out (preorder: children after their parent); returns its index.
/// Nodes left to a subtree (Work::pending_below) are recorded in pending with left = right = 0.
std::uint32_t build_range(const Work& w, std::uint32_t b, std::uint32_t e, std::vector<Tree::Node>& out,
                          std::vector<std::uint32_t>* pending) {
  const auto idx = static_cast<std::uint32_t>(out.size());
  out.push_back(Tree::Node{});
  Tree::Node nd{};
  nd.begin = b;
  nd.end = e;
  for (int k = 0; k < 3; ++k) {
    const double* xk = w.x[k];
    double lo = xk[b], hi = lo;
#pragma omp simd reduction(min : lo) reduction(max : hi)
    for (std::uint32_t s = b; s < e; ++s) { lo = std::min(lo, xk[s]); hi = std::max(hi, xk[s]); }
    nd.lo[k] = lo;
    nd.hi[k] = hi;
  }
  if (pending && e - b <= w.pending_below && e - b > w.leaf) {
    pending->push_back(idx);
  } else if (e - b > w.leaf) {
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (nd.hi[k] - nd.lo[k] > nd.hi[axis] - nd.lo[axis]) axis = k;
    const std::uint32_t c = split(w, b, e, axis, 0.5 * (nd.lo[axis] + nd.hi[axis]));
    nd.left = build_range(w, b, c, out, pending);
    nd.right = build_range(w, c, e, out, pending);
  }
  out[idx] = nd;
  return idx;
}

/// Largest distance of a member from the node's centre of mass, m.
double member_radius(const PointSet& src, const Tree::Node& nd) {
  const double *x = src.x[0].data(), *y = src.x[1].data(), *z = src.x[2].data();
  double b2 = 0;
#pragma omp simd reduction(max : b2)
  for (std::uint32_t i = nd.begin; i < nd.end; ++i) {
    const double dx = x[i] - nd.com[0], dy = y[i] - nd.com[1], dz = z[i] - nd.com[2];
    b2 = std::max(b2, dx * dx + dy * dy + dz * dz);
  }
  return std::sqrt(b2);
}

/// Moments of a leaf from its particles.
void leaf_moments(const PointSet& src, Tree::Node& nd) {
  double M = 0, cm[3] = {0, 0, 0}, hmax = 0;
  for (std::uint32_t i = nd.begin; i < nd.end; ++i) {
    M += src.m[i];
    for (int k = 0; k < 3; ++k) cm[k] += src.m[i] * src.x[k][i];
    hmax = std::max(hmax, src.h[i]);
  }
  for (int k = 0; k < 3; ++k) nd.com[k] = M > 0 ? cm[k] / M : 0.5 * (nd.lo[k] + nd.hi[k]);
  double Q[6] = {0, 0, 0, 0, 0, 0};
  for (std::uint32_t i = nd.begin; i < nd.end; ++i) {
    const double d[3] = {src.x[0][i] - nd.com[0], src.x[1][i] - nd.com[1], src.x[2][i] - nd.com[2]};
    const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2], m = src.m[i];
    Q[0] += m * (3 * d[0] * d[0] - r2);
    Q[1] += m * (3 * d[1] * d[1] - r2);
    Q[2] += m * (3 * d[2] * d[2] - r2);
    Q[3] += m * 3 * d[0] * d[1];
    Q[4] += m * 3 * d[0] * d[2];
    Q[5] += m * 3 * d[1] * d[2];
  }
  nd.mass = M;
  nd.hmax = hmax;
  for (int k = 0; k < 6; ++k) nd.quad[k] = Q[k];
  nd.bmax = member_radius(src, nd);
}

/// Moments of a parent from its children: M, com, and Q = sum_c [Q_c + M_c (3 s s - s^2 I)], s = com_c - com.
void parent_moments(const PointSet& src, const Tree::Node& l, const Tree::Node& r, Tree::Node& nd) {
  const double M = l.mass + r.mass;
  for (int k = 0; k < 3; ++k)
    nd.com[k] = M > 0 ? (l.mass * l.com[k] + r.mass * r.com[k]) / M : 0.5 * (nd.lo[k] + nd.hi[k]);
  double Q[6] = {0, 0, 0, 0, 0, 0};
  for (const Tree::Node* c : {&l, &r}) {
    const double s[3] = {c->com[0] - nd.com[0], c->com[1] - nd.com[1], c->com[2] - nd.com[2]};
    const double s2 = s[0] * s[0] + s[1] * s[1] + s[2] * s[2], m = c->mass;
    Q[0] += c->quad[0] + m * (3 * s[0] * s[0] - s2);
    Q[1] += c->quad[1] + m * (3 * s[1] * s[1] - s2);
    Q[2] += c->quad[2] + m * (3 * s[2] * s[2] - s2);
    Q[3] += c->quad[3] + m * 3 * s[0] * s[1];
    Q[4] += c->quad[4] + m * 3 * s[0] * s[2];
    Q[5] += c->quad[5] + m * 3 * s[1] * s[2];
  }
  nd.mass = M;
  nd.hmax = std::max(l.hmax, r.hmax);
  for (int k = 0; k < 6; ++k) nd.quad[k] = Q[k];
  nd.bmax = member_radius(src, nd);
}

/// Moments of nodes [0, last) of an array whose children have larger indices; nodes in skip (sorted)
/// already have theirs.
void moments(const PointSet& src, std::vector<Tree::Node>& nodes, std::size_t last, const std::vector<std::uint32_t>& skip) {
  for (std::size_t c = last; c-- > 0;) {
    if (std::binary_search(skip.begin(), skip.end(), static_cast<std::uint32_t>(c))) continue;
    Tree::Node& nd = nodes[c];
    if (nd.left == 0) leaf_moments(src, nd);
    else parent_moments(src, nodes[nd.left], nodes[nd.right], nd);
  }
}

}  // namespace

void Tree::build(const PointSet& s, int leaf_size) {
  const std::size_t n = s.size();
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0u);
  for (int k = 0; k < 3; ++k) src_.x[k] = s.x[k];
  src_.m.resize(n);
  src_.h.resize(n);
  nodes_.clear();
  if (n == 0) return;
  Work w{{src_.x[0].data(), src_.x[1].data(), src_.x[2].data()}, order_.data(),
         static_cast<std::uint32_t>(std::max(1, leaf_size)), 0};
  // Top levels here; subtrees of at most n/64 members in parallel (small sets: all here, as the start
  // of a parallel region costs more than the work).
  if (n >= (1u << 17)) w.pending_below = static_cast<std::uint32_t>(n / 64);
  std::vector<std::uint32_t> pending;
  build_range(w, 0, static_cast<std::uint32_t>(n), nodes_, &pending);
  const std::size_t top = nodes_.size();
  // Masses and softening lengths in tree order, where the order is final: the top part's leaves here,
  // each subtree's members once it is built.
  const auto gather_mh = [&](std::uint32_t b, std::uint32_t e) {
    for (std::uint32_t i = b; i < e; ++i) { src_.m[i] = s.m[order_[i]]; src_.h[i] = s.h[order_[i]]; }
  };
  for (std::size_t c = 0; c < top; ++c) {
    const Node& nd = nodes_[c];
    if (nd.left == 0 && !std::binary_search(pending.begin(), pending.end(), static_cast<std::uint32_t>(c)))
      gather_mh(nd.begin, nd.end);
  }
  std::vector<std::vector<Node>>& sub = sub_;  // kept between builds (no new pages each step)
  if (sub.size() < pending.size()) sub.resize(pending.size());
  const Work ws{w.x, w.ord, w.leaf, 0};
#pragma omp parallel for schedule(dynamic, 1) if (pending.size() > 1)
  for (std::size_t p = 0; p < pending.size(); ++p) {
    const Node& root = nodes_[pending[p]];
    sub[p].clear();
    build_range(ws, root.begin, root.end, sub[p], nullptr);
    gather_mh(root.begin, root.end);
    moments(src_, sub[p], sub[p].size(), {});
  }
  // Join: subtree root -> its pending slot, the rest appended (children keep larger indices).
  for (std::size_t p = 0; p < pending.size(); ++p) {
    const auto offset = static_cast<std::uint32_t>(nodes_.size()) - 1;  // local k >= 1 -> offset + k
    for (Node& nd : sub[p])
      if (nd.left != 0) { nd.left += offset; nd.right += offset; }
    nodes_[pending[p]] = sub[p][0];
    nodes_.insert(nodes_.end(), sub[p].begin() + 1, sub[p].end());
  }
  moments(src_, nodes_, top, pending);
}

}  // namespace qdstar::gravity
