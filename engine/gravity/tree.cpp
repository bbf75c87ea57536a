// qdstar engine: the gravity tree (gravity.hpp). Build: recursive split at the midpoint of the
// longest side of the bounding box; moments about each node's centre of mass. Walk: one interaction
// list per leaf of targets; a node is used whole (monopole + quadrupole) when
//   b_max < theta * d_min   (Salmon & Warren 1994, with d_min the distance from the node's centre of
//                            mass to the target group's box), and
//   the boxes are at least 3 (h_i + h_j)/2 apart (every pair in the exact Newtonian range),
// else opened; leaves that are not accepted interact particle by particle with the softened law.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "gravity/gravity.hpp"
#include "gravity/softening.hpp"

namespace qdstar::gravity {
namespace {

struct Box {
  double lo[3], hi[3];
};

/// Distance from a point to a box (0 inside), m.
double point_box_dist(const double p[3], const double lo[3], const double hi[3]) {
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double d = std::max({lo[k] - p[k], 0.0, p[k] - hi[k]});
    d2 += d * d;
  }
  return std::sqrt(d2);
}

/// Distance between two boxes (0 if they overlap), m.
double box_box_dist(const double alo[3], const double ahi[3], const double blo[3], const double bhi[3]) {
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double d = std::max({blo[k] - ahi[k], 0.0, alo[k] - bhi[k]});
    d2 += d * d;
  }
  return std::sqrt(d2);
}

/// Softened pair: adds the pull of mass m at separation d = x_target - x_source (m) to a and phi.
inline void add_pair(const SofteningTable& tab, double G, double m, double hij, const double d[3], double r2,
                     double a[3], double& phi) {
  const double r = std::sqrt(r2);
  double g, p;
  if (r >= kSoftSupport * hij) {
    const double ir = 1.0 / r;
    g = ir * ir * ir;
    p = ir;
  } else {
    tab.factors(r / hij, g, p);
    const double ih = 1.0 / hij;
    g *= ih * ih * ih;
    p *= ih;
  }
  for (int k = 0; k < 3; ++k) a[k] -= G * m * g * d[k];
  phi -= G * m * p;
}

/// Monopole + quadrupole of a node at separation d = x_target - com (m):
///   phi = -G [M/r + (d.Q.d)/(2 r^5)],  a = -G M d/r^3 + G [Q d/r^5 - (5/2)(d.Q.d) d/r^7].
inline void add_node(double G, const Tree::Node& nd, const double d[3], double a[3], double& phi) {
  const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  const double ir2 = 1.0 / r2, ir = std::sqrt(ir2);
  const double ir3 = ir * ir2, ir5 = ir3 * ir2, ir7 = ir5 * ir2;
  const double* Q = nd.quad;
  const double Qd[3] = {Q[0] * d[0] + Q[3] * d[1] + Q[4] * d[2], Q[3] * d[0] + Q[1] * d[1] + Q[5] * d[2],
                        Q[4] * d[0] + Q[5] * d[1] + Q[2] * d[2]};
  const double dQd = d[0] * Qd[0] + d[1] * Qd[1] + d[2] * Qd[2];
  for (int k = 0; k < 3; ++k) a[k] += G * (-nd.mass * ir3 * d[k] + Qd[k] * ir5 - 2.5 * dQd * ir7 * d[k]);
  phi -= G * (nd.mass * ir + 0.5 * dQd * ir5);
}

void prepare_field(std::size_t n, Field& out) {
  for (auto& c : out.a) c.assign(n, 0.0);
  out.phi.assign(n, 0.0);
}

}  // namespace

void Tree::build(const PointSet& s, int leaf_size) {
  const std::size_t n = s.size();
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0u);
  for (int k = 0; k < 3; ++k) src_.x[k] = s.x[k];
  src_.m = s.m;
  src_.h = s.h;
  nodes_.clear();
  if (n == 0) return;
  nodes_.reserve(4 * (n / static_cast<std::size_t>(std::max(1, leaf_size)) + 1));
  build_node(0, static_cast<std::uint32_t>(n), std::max(1, leaf_size));
  // Sources in tree order for cache-friendly leaf scans.
  for (int k = 0; k < 3; ++k) {
    std::vector<double> t(n);
    for (std::size_t i = 0; i < n; ++i) t[i] = s.x[k][order_[i]];
    src_.x[k] = std::move(t);
  }
  for (std::size_t i = 0; i < n; ++i) { src_.m[i] = s.m[order_[i]]; src_.h[i] = s.h[order_[i]]; }
  // Moments, children before parents (children have larger indices).
  for (std::size_t c = nodes_.size(); c-- > 0;) {
    Node& nd = nodes_[c];
    double M = 0, cm[3] = {0, 0, 0}, hmax = 0;
    for (std::uint32_t i = nd.begin; i < nd.end; ++i) {
      M += src_.m[i];
      for (int k = 0; k < 3; ++k) cm[k] += src_.m[i] * src_.x[k][i];
      hmax = std::max(hmax, src_.h[i]);
    }
    for (int k = 0; k < 3; ++k) cm[k] = M > 0 ? cm[k] / M : 0.5 * (nd.lo[k] + nd.hi[k]);
    double Q[6] = {0, 0, 0, 0, 0, 0}, b2 = 0;
    for (std::uint32_t i = nd.begin; i < nd.end; ++i) {
      const double d[3] = {src_.x[0][i] - cm[0], src_.x[1][i] - cm[1], src_.x[2][i] - cm[2]};
      const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      Q[0] += src_.m[i] * (3 * d[0] * d[0] - r2);
      Q[1] += src_.m[i] * (3 * d[1] * d[1] - r2);
      Q[2] += src_.m[i] * (3 * d[2] * d[2] - r2);
      Q[3] += src_.m[i] * 3 * d[0] * d[1];
      Q[4] += src_.m[i] * 3 * d[0] * d[2];
      Q[5] += src_.m[i] * 3 * d[1] * d[2];
      b2 = std::max(b2, r2);
    }
    nd.mass = M;
    nd.hmax = hmax;
    nd.bmax = std::sqrt(b2);
    for (int k = 0; k < 3; ++k) nd.com[k] = cm[k];
    for (int k = 0; k < 6; ++k) nd.quad[k] = Q[k];
  }
}

std::uint32_t Tree::build_node(std::uint32_t begin, std::uint32_t end, int leaf_size) {
  const auto idx = static_cast<std::uint32_t>(nodes_.size());
  nodes_.push_back(Node{});
  Node nd{};
  nd.begin = begin;
  nd.end = end;
  for (int k = 0; k < 3; ++k) { nd.lo[k] = src_.x[k][order_[begin]]; nd.hi[k] = nd.lo[k]; }
  for (std::uint32_t s = begin; s < end; ++s)
    for (int k = 0; k < 3; ++k) {
      nd.lo[k] = std::min(nd.lo[k], src_.x[k][order_[s]]);
      nd.hi[k] = std::max(nd.hi[k], src_.x[k][order_[s]]);
    }
  if (end - begin > static_cast<std::uint32_t>(leaf_size)) {
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (nd.hi[k] - nd.lo[k] > nd.hi[axis] - nd.lo[axis]) axis = k;
    const double mid = 0.5 * (nd.lo[axis] + nd.hi[axis]);
    auto* first = order_.data() + begin;
    auto* last = order_.data() + end;
    auto* cut = std::partition(first, last, [&](std::uint32_t i) { return src_.x[axis][i] < mid; });
    // Coincident points (zero extent) or a degenerate split: halve by count instead.
    if (cut == first || cut == last) {
      cut = first + (end - begin) / 2;
      std::nth_element(first, cut, last, [&](std::uint32_t a, std::uint32_t b) { return src_.x[axis][a] < src_.x[axis][b]; });
    }
    const auto c = static_cast<std::uint32_t>(cut - order_.data());
    nd.left = build_node(begin, c, leaf_size);
    nd.right = build_node(c, end, leaf_size);
  }
  nodes_[idx] = nd;
  return idx;
}

void Tree::walk(const PointSet& t, const std::vector<std::uint32_t>& order, std::uint32_t tb, std::uint32_t te,
                const std::vector<std::int64_t>* self, const std::vector<double>* a_ref, const Options& opt,
                Field& out, std::vector<std::uint32_t>& cells, std::vector<std::uint32_t>& parts) const {
  // The target group's box, largest softening and smallest reference acceleration.
  double lo[3], hi[3], ht = 0, amin = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) { lo[k] = t.x[k][order[tb]]; hi[k] = lo[k]; }
  for (std::uint32_t s = tb; s < te; ++s) {
    const std::uint32_t i = order[s];
    for (int k = 0; k < 3; ++k) { lo[k] = std::min(lo[k], t.x[k][i]); hi[k] = std::max(hi[k], t.x[k][i]); }
    ht = std::max(ht, t.h[i]);
    if (a_ref) amin = std::min(amin, (*a_ref)[i]);
  }
  const double rel = a_ref && opt.alpha > 0 ? opt.alpha * amin / opt.G : -1;  // kg/m^2
  cells.clear();
  parts.clear();
  std::vector<std::uint32_t> stack{0};
  while (!stack.empty()) {
    const Node& nd = nodes_[stack.back()];
    stack.pop_back();
    const double dcom = point_box_dist(nd.com, lo, hi);
    bool far = nd.bmax < opt.theta * dcom &&
               box_box_dist(lo, hi, nd.lo, nd.hi) >= 0.5 * kSoftSupport * (ht + nd.hmax);
    if (far && rel >= 0) {
      const double d2 = dcom * dcom;
      far = nd.mass * nd.bmax * nd.bmax * nd.bmax <= rel * d2 * d2 * dcom;
    }
    if (far) { cells.push_back(static_cast<std::uint32_t>(&nd - nodes_.data())); continue; }
    if (nd.left == 0) {
      for (std::uint32_t s = nd.begin; s < nd.end; ++s) parts.push_back(s);
      continue;
    }
    stack.push_back(nd.left);
    stack.push_back(nd.right);
  }
  const double G = opt.G;
  const SofteningTable& tab = SofteningTable::get();
  for (std::uint32_t s = tb; s < te; ++s) {
    const std::uint32_t i = order[s];
    const double xi[3] = {t.x[0][i], t.x[1][i], t.x[2][i]};
    const std::int64_t me = self ? (*self)[i] : -1;
    double a[3] = {0, 0, 0}, phi = 0;
    for (const std::uint32_t c : cells) {
      const Node& nd = nodes_[c];
      const double d[3] = {xi[0] - nd.com[0], xi[1] - nd.com[1], xi[2] - nd.com[2]};
      add_node(G, nd, d, a, phi);
    }
    for (const std::uint32_t j : parts) {
      if (static_cast<std::int64_t>(order_[j]) == me) continue;
      const double d[3] = {xi[0] - src_.x[0][j], xi[1] - src_.x[1][j], xi[2] - src_.x[2][j]};
      const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      add_pair(tab, G, src_.m[j], 0.5 * (t.h[i] + src_.h[j]), d, r2, a, phi);
    }
    for (int k = 0; k < 3; ++k) out.a[k][i] = a[k];
    out.phi[i] = phi;
  }
}

void Tree::field_at_sources(const Options& opt, Field& out, const std::vector<double>* a_ref) const {
  const std::size_t n = size();
  prepare_field(n, out);
  if (n == 0) return;
  std::vector<double> aref;  // |a| in tree order
  if (opt.alpha > 0) {
    if (a_ref) {
      aref.resize(n);
      for (std::size_t s = 0; s < n; ++s) aref[s] = (*a_ref)[order_[s]];
    } else {
      Options geo = opt;
      geo.alpha = 0;
      Field f0;
      field_at_sources(geo, f0);
      aref = magnitudes(f0);
      std::vector<double> t(n);
      for (std::size_t s = 0; s < n; ++s) t[s] = aref[order_[s]];
      aref = std::move(t);
    }
  }
  // Targets are the sources themselves, in tree order; the groups are the leaves.
  std::vector<std::uint32_t> ident(n);
  std::iota(ident.begin(), ident.end(), 0u);
  std::vector<std::int64_t> self(order_.begin(), order_.end());  // target s is source order_[s]
  std::vector<std::uint32_t> leaves;
  for (std::uint32_t c = 0; c < nodes_.size(); ++c)
    if (nodes_[c].left == 0) leaves.push_back(c);
  Field tmp;
  prepare_field(n, tmp);
#pragma omp parallel
  {
    std::vector<std::uint32_t> cells, parts;
#pragma omp for schedule(dynamic, 4)
    for (std::size_t l = 0; l < leaves.size(); ++l) {
      const Node& nd = nodes_[leaves[l]];
      walk(src_, ident, nd.begin, nd.end, &self, aref.empty() ? nullptr : &aref, opt, tmp, cells, parts);
    }
  }
  // Back to source order.
  for (std::size_t s = 0; s < n; ++s) {
    const std::uint32_t i = order_[s];
    for (int k = 0; k < 3; ++k) out.a[k][i] = tmp.a[k][s];
    out.phi[i] = tmp.phi[s];
  }
}

void Tree::field_at(const PointSet& targets, const std::vector<std::int64_t>* self, const Options& opt,
                    Field& out) const {
  const std::size_t n = targets.size();
  prepare_field(n, out);
  if (n == 0 || size() == 0) return;
  std::vector<double> aref;
  if (opt.alpha > 0) {
    Options geo = opt;
    geo.alpha = 0;
    Field f0;
    field_at(targets, self, geo, f0);
    aref = magnitudes(f0);
  }
  // Group the targets spatially with a tree of their own; its leaves share interaction lists.
  Tree groups;
  groups.build(targets, opt.leaf_size);
  std::vector<std::uint32_t> leaves;
  for (std::uint32_t c = 0; c < groups.nodes_.size(); ++c)
    if (groups.nodes_[c].left == 0) leaves.push_back(c);
#pragma omp parallel
  {
    std::vector<std::uint32_t> cells, parts;
#pragma omp for schedule(dynamic, 4)
    for (std::size_t l = 0; l < leaves.size(); ++l) {
      const Node& nd = groups.nodes_[leaves[l]];
      walk(targets, groups.order_, nd.begin, nd.end, self, aref.empty() ? nullptr : &aref, opt, out, cells, parts);
    }
  }
}

void direct_sum(const PointSet& s, const PointSet& t, const std::vector<std::int64_t>* self, const Options& opt,
                Field& out) {
  const std::size_t n = t.size();
  prepare_field(n, out);
  const SofteningTable& tab = SofteningTable::get();
#pragma omp parallel for schedule(dynamic, 16)
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t me = self ? (*self)[i] : -1;
    double a[3] = {0, 0, 0}, phi = 0;
    for (std::size_t j = 0; j < s.size(); ++j) {
      if (static_cast<std::int64_t>(j) == me) continue;
      const double d[3] = {t.x[0][i] - s.x[0][j], t.x[1][i] - s.x[1][j], t.x[2][i] - s.x[2][j]};
      const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      add_pair(tab, opt.G, s.m[j], 0.5 * (t.h[i] + s.h[j]), d, r2, a, phi);
    }
    for (int k = 0; k < 3; ++k) out.a[k][i] = a[k];
    out.phi[i] = phi;
  }
}

std::vector<double> magnitudes(const Field& f) {
  std::vector<double> a(f.phi.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    a[i] = std::sqrt(f.a[0][i] * f.a[0][i] + f.a[1][i] * f.a[1][i] + f.a[2][i] * f.a[2][i]);
  return a;
}

double potential_energy(const PointSet& s, const Field& f) {
  double w = 0;
  for (std::size_t i = 0; i < s.size(); ++i) w += 0.5 * s.m[i] * f.phi[i];
  return w;
}

}  // namespace qdstar::gravity
