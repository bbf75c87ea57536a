// qdstar engine: the gravity walk (gravity.hpp; the build is in build.cpp). One interaction list per
// group of targets (the largest nodes with at most group_size members); a node is used whole
// (monopole + quadrupole) when
//   b_max < theta * d_min   (Salmon & Warren 1994, with d_min the distance from the node's centre of
//                            mass to the target group's box), and
//   the boxes are at least 3 (h_i + h_j)/2 apart (every pair in the exact Newtonian range), and
//   G M b_max^3 / d_min^5 <= alpha |a|_min (relative criterion, when |a| of a previous pass is given),
// else opened; the particles of leaves that are not accepted are met one by one: Newtonian point
// masses if beyond the softening range of the whole group's box, else with the softened law. The lists
// are gathered into contiguous arrays and applied by the vectorised loops of interactions.cpp.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

#include "gravity/gravity.hpp"
#include "gravity/softening.hpp"
#include "gravity/interactions.hpp"

namespace qdstar::gravity {
namespace {

/// Squared distance from a point to a box (0 inside), m^2.
inline double point_box_dist2(const double p[3], const double lo[3], const double hi[3]) {
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double d = std::max(std::max(lo[k] - p[k], 0.0), p[k] - hi[k]);
    d2 += d * d;
  }
  return d2;
}

/// Squared distance between two boxes (0 if they overlap), m^2.
inline double box_box_dist2(const double alo[3], const double ahi[3], const double blo[3], const double bhi[3]) {
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double d = std::max(std::max(blo[k] - ahi[k], 0.0), alo[k] - bhi[k]);
    d2 += d * d;
  }
  return d2;
}

/// Softened pair: adds the pull of mass m at separation d = x_target - x_source (m) to a and phi.
inline void add_pair(const SofteningSeries& ser, double G, double m, double hij, const double d[3], double r2,
                     double a[3], double& phi) {
  const double r = std::sqrt(r2);
  double g, p;
  if (r >= kSoftSupport * hij) {
    const double ir = 1.0 / r;
    g = ir * ir * ir;
    p = ir;
  } else {
    const double ih = 1.0 / hij;
    ser.factors_q2(r2 * ih * ih, g, p);
    g *= ih * ih * ih;
    p *= ih;
  }
  for (int k = 0; k < 3; ++k) a[k] -= G * m * g * d[k];
  phi -= G * m * p;
}

void prepare_field(std::size_t n, Field& out) {
  for (auto& c : out.a) c.assign(n, 0.0);
  out.phi.assign(n, 0.0);
}

}  // namespace

namespace {

using detail::CellList;
using detail::PartList;
using detail::Targets;

/// Per-thread scratch of the walk.
struct Scratch {
  CellList cells;
  PartList points, parts;  ///< particles beyond every target's softening range; the others
  Targets tg;
  std::vector<std::int64_t> self;   ///< per target: tree position of its own source, or -1
  std::vector<double> aref;         ///< per target: |a| of a previous pass (relative criterion), m/s^2
  std::vector<std::uint32_t> stack;
  std::vector<std::array<std::uint32_t, 3>> ranges;  ///< runs of tree positions in parts: begin, end, list offset
};

/// The nodes that are walked for: the largest nodes with at most group_size members (leaves if
/// smaller nodes are not there), in tree order.
std::vector<std::uint32_t> groups_of(const std::vector<Tree::Node>& nodes, int group_size) {
  std::vector<std::uint32_t> out, stack{0};
  const auto gs = static_cast<std::uint32_t>(std::max(1, group_size));
  while (!stack.empty()) {
    const std::uint32_t c = stack.back();
    stack.pop_back();
    const Tree::Node& nd = nodes[c];
    if (nd.left == 0 || nd.end - nd.begin <= gs) { out.push_back(c); continue; }
    stack.push_back(nd.right);
    stack.push_back(nd.left);
  }
  return out;
}

/// The interaction list of the targets in w.tg (their box, largest h and smallest |a|): a node is used
/// whole when b_max < theta d_min, every pair is beyond the softening, and (relative criterion)
/// G M b_max^3 / d^5 <= alpha |a|_min; else opened, leaves particle by particle.
void gather(const std::vector<Tree::Node>& nodes, const PointSet& src, const Options& opt, Scratch& w) {
  const Targets& t = w.tg;
  double lo[3] = {t.x[0], t.y[0], t.z[0]}, hi[3] = {lo[0], lo[1], lo[2]};
  double ht = 0, amin = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double p[3] = {t.x[i], t.y[i], t.z[i]};
    for (int k = 0; k < 3; ++k) { lo[k] = std::min(lo[k], p[k]); hi[k] = std::max(hi[k], p[k]); }
    ht = std::max(ht, t.h[i]);
    if (!w.aref.empty()) amin = std::min(amin, w.aref[i]);
  }
  const double rel = !w.aref.empty() && opt.alpha > 0 ? opt.alpha * amin / opt.G : -1;  // kg/m^2
  w.cells.clear();
  w.points.clear();
  w.parts.clear();
  w.ranges.clear();
  w.stack.assign(1, 0);
  const double th2 = opt.theta * opt.theta;
  while (!w.stack.empty()) {
    const Tree::Node& nd = nodes[w.stack.back()];
    w.stack.pop_back();
    // Squared distances: com to the targets' box (d), box to box (for the softening range).
    const double d2 = point_box_dist2(nd.com, lo, hi);
    const double s = 0.5 * kSoftSupport * (ht + nd.hmax);
    bool far = nd.bmax * nd.bmax < th2 * d2 && box_box_dist2(lo, hi, nd.lo, nd.hi) >= s * s;
    if (far && rel >= 0) far = nd.mass * nd.bmax * nd.bmax * nd.bmax <= rel * d2 * d2 * std::sqrt(d2);
    if (far) {
      CellList& c = w.cells;
      c.x.push_back(nd.com[0]); c.y.push_back(nd.com[1]); c.z.push_back(nd.com[2]); c.m.push_back(nd.mass);
      c.qxx.push_back(nd.quad[0]); c.qyy.push_back(nd.quad[1]); c.qzz.push_back(nd.quad[2]);
      c.qxy.push_back(nd.quad[3]); c.qxz.push_back(nd.quad[4]); c.qyz.push_back(nd.quad[5]);
      continue;
    }
    if (nd.left == 0) {
      // Particle by particle: softened only if within 3 (h_max + h_j)/2 of the targets' box.
      if (box_box_dist2(lo, hi, nd.lo, nd.hi) > s * s) {  // the whole leaf beyond: point masses
        PartList& p = w.points;
        p.x.insert(p.x.end(), src.x[0].begin() + nd.begin, src.x[0].begin() + nd.end);
        p.y.insert(p.y.end(), src.x[1].begin() + nd.begin, src.x[1].begin() + nd.end);
        p.z.insert(p.z.end(), src.x[2].begin() + nd.begin, src.x[2].begin() + nd.end);
        p.m.insert(p.m.end(), src.m.begin() + nd.begin, src.m.begin() + nd.end);
        continue;
      }
      for (std::uint32_t j = nd.begin; j < nd.end; ++j) {
        const double xj[3] = {src.x[0][j], src.x[1][j], src.x[2][j]};
        const double sj = 0.5 * kSoftSupport * (ht + src.h[j]);
        const bool soft = point_box_dist2(xj, lo, hi) <= sj * sj;
        PartList& p = soft ? w.parts : w.points;
        if (soft && (w.ranges.empty() || w.ranges.back()[1] != j))
          w.ranges.push_back({j, j, static_cast<std::uint32_t>(p.size())});
        if (soft) w.ranges.back()[1] = j + 1;
        p.x.push_back(xj[0]); p.y.push_back(xj[1]); p.z.push_back(xj[2]); p.m.push_back(src.m[j]);
        if (soft) p.h.push_back(src.h[j]);
      }
      continue;
    }
    // The walk waits on memory (nodes far apart in a large tree): fetch both children ahead.
    __builtin_prefetch(&nodes[nd.left]);
    __builtin_prefetch(&nodes[nd.right]);
    __builtin_prefetch(reinterpret_cast<const char*>(&nodes[nd.right]) + 64);
    w.stack.push_back(nd.left);
    w.stack.push_back(nd.right);
  }
  // Each target's own source, where it is in the particle list, is skipped.
  for (std::size_t i = 0; i < t.size(); ++i) {
    w.tg.skip[i] = -1;
    const std::int64_t sp = w.self[i];
    if (sp < 0) continue;
    for (const auto& r : w.ranges)
      if (sp >= r[0] && sp < r[1]) { w.tg.skip[i] = r[2] + (sp - r[0]); break; }
  }
}

/// Loads targets [tb, te) of t in the given order into w (self: tree position of each one's own source).
template <class Self>
void load_targets(const PointSet& t, const std::uint32_t* order, std::uint32_t tb, std::uint32_t te,
                  const std::vector<double>* aref, Self self, Scratch& w) {
  const std::size_t n = te - tb;
  w.tg.resize(n);
  w.self.resize(n);
  w.aref.resize(aref ? n : 0);
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t i = order[tb + k];
    w.tg.x[k] = t.x[0][i]; w.tg.y[k] = t.x[1][i]; w.tg.z[k] = t.x[2][i]; w.tg.h[k] = t.h[i];
    w.self[k] = self(i);
    if (aref) w.aref[k] = (*aref)[i];
  }
}

/// Interaction list and sums for the targets loaded in w; writes G * sums to out at the targets' indices.
void eval_group(const std::vector<Tree::Node>& nodes, const PointSet& src, const Options& opt,
                const std::uint32_t* order, std::uint32_t tb, Scratch& w, Field& out) {
  gather(nodes, src, opt, w);
  detail::add_cells(w.cells, w.tg);
  detail::add_points(w.points, w.tg);
  detail::add_particles(w.parts, w.tg);
  for (std::size_t k = 0; k < w.tg.size(); ++k) {
    const std::uint32_t i = order[tb + k];
    out.a[0][i] = opt.G * w.tg.ax[k];
    out.a[1][i] = opt.G * w.tg.ay[k];
    out.a[2][i] = opt.G * w.tg.az[k];
    out.phi[i] = opt.G * w.tg.phi[k];
  }
}

}  // namespace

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
  // Targets are the sources themselves, in tree order; target s is source s.
  const std::vector<std::uint32_t> groups = groups_of(nodes_, opt.group_size);
  std::vector<std::uint32_t> ident(n);
  std::iota(ident.begin(), ident.end(), 0u);
  Field tmp;
  prepare_field(n, tmp);
#pragma omp parallel
  {
    Scratch w;
#pragma omp for schedule(dynamic, 2)
    for (std::size_t g = 0; g < groups.size(); ++g) {
      const Node& nd = nodes_[groups[g]];
      load_targets(src_, ident.data(), nd.begin, nd.end, aref.empty() ? nullptr : &aref,
                   [](std::uint32_t s) { return static_cast<std::int64_t>(s); }, w);
      eval_group(nodes_, src_, opt, ident.data(), nd.begin, w, tmp);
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
  // Group the targets spatially with a tree of their own; its groups share interaction lists.
  Tree groups;
  groups.build(targets, opt.leaf_size);
  const std::vector<std::uint32_t> gl = groups_of(groups.nodes_, opt.group_size);
  // Tree position of each source index (for the self exclusion).
  std::vector<std::int64_t> rank(self ? size() : 0);
  for (std::size_t s = 0; s < rank.size(); ++s) rank[order_[s]] = static_cast<std::int64_t>(s);
  const auto self_pos = [&](std::uint32_t i) -> std::int64_t {
    if (!self) return -1;
    const std::int64_t j = (*self)[i];
    return j >= 0 && static_cast<std::size_t>(j) < rank.size() ? rank[static_cast<std::size_t>(j)] : -1;
  };
#pragma omp parallel
  {
    Scratch w;
#pragma omp for schedule(dynamic, 2)
    for (std::size_t g = 0; g < gl.size(); ++g) {
      const Node& nd = groups.nodes_[gl[g]];
      load_targets(targets, groups.order_.data(), nd.begin, nd.end, aref.empty() ? nullptr : &aref, self_pos, w);
      eval_group(nodes_, src_, opt, groups.order_.data(), nd.begin, w, out);
    }
  }
}

void direct_sum(const PointSet& s, const PointSet& t, const std::vector<std::int64_t>* self, const Options& opt,
                Field& out) {
  const std::size_t n = t.size();
  prepare_field(n, out);
  const SofteningSeries& ser = SofteningSeries::get();
#pragma omp parallel for schedule(dynamic, 16)
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t me = self ? (*self)[i] : -1;
    double a[3] = {0, 0, 0}, phi = 0;
    for (std::size_t j = 0; j < s.size(); ++j) {
      if (static_cast<std::int64_t>(j) == me) continue;
      const double d[3] = {t.x[0][i] - s.x[0][j], t.x[1][i] - s.x[1][j], t.x[2][i] - s.x[2][j]};
      const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      add_pair(ser, opt.G, s.m[j], 0.5 * (t.h[i] + s.h[j]), d, r2, a, phi);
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
