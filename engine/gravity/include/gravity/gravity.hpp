// qdstar engine: self-gravity. A tree (binary, split at the midpoint of the longest side) with
// monopole + quadrupole moments about each node's centre of mass, the Salmon-Warren opening test
// b_max / d < theta, and the kernel-consistent softening of softening.hpp; walked once per group
// (the largest nodes of at most group_size targets share one interaction list), the list gathered into
// contiguous arrays and applied by vectorised loops. direct_sum() is the O(N^2) oracle.
// Units: SI (positions m, masses kg, h m, G m^3 kg^-1 s^-2, accelerations m/s^2, potentials J/kg).
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace qdstar::gravity {

/// Newton's constant, m^3 kg^-1 s^-2 (CODATA 2018).
inline constexpr double kG = 6.67430e-11;

/// Point masses with softening lengths (structure of arrays).
struct PointSet {
  std::array<std::vector<double>, 3> x;  ///< position, m
  std::vector<double> m;                 ///< mass, kg
  std::vector<double> h;                 ///< softening (= SPH smoothing) length, m
  std::size_t size() const { return m.size(); }
  void resize(std::size_t n) { for (auto& c : x) c.resize(n); m.resize(n); h.resize(n); }
};

struct Options {
  double G = kG;        ///< gravitational constant, m^3 kg^-1 s^-2
  double theta = 0.5;   ///< opening angle: a node is used whole only if b_max < theta d
  /// Relative criterion (cf. Springel 2005): a node is used whole only if its first neglected term,
  /// G M b_max^3 / d^5, is below alpha |a| of the target (|a| from a previous evaluation); 0 = off.
  double alpha = 2e-4;
  int leaf_size = 16;   ///< particles per leaf (met particle by particle when opened)
  int group_size = 64;  ///< targets per shared interaction list (the largest nodes with at most this many)
};

/// Acceleration and potential at a set of targets.
struct Field {
  std::array<std::vector<double>, 3> a;  ///< acceleration, m/s^2
  std::vector<double> phi;               ///< specific potential, J/kg
};

class Tree {
 public:
  /// Copies the sources into tree order and computes the moments.
  void build(const PointSet& sources, int leaf_size = 16);
  /// Field at the sources themselves (each source's own term excluded). a_ref: |a| per source from a
  /// previous evaluation for the relative criterion; if null (and alpha > 0) a geometric-only pass
  /// supplies it first.
  void field_at_sources(const Options& opt, Field& out, const std::vector<double>* a_ref = nullptr) const;
  /// Field at other points. self (optional): self[t] is the source index that target t is, whose own
  /// term is excluded, or -1. Relative criterion as above (a geometric pass first).
  void field_at(const PointSet& targets, const std::vector<std::int64_t>* self, const Options& opt,
                Field& out) const;
  std::size_t size() const { return src_.size(); }
  std::size_t nodes() const { return nodes_.size(); }

  struct Node {  // what the walk's opening test reads first (two cache lines), the quadrupole last
    double com[3];           ///< centre of mass, m
    double lo[3], hi[3];     ///< bounding box, m
    double mass, bmax, hmax; ///< kg; largest distance of a member from com (m); largest h (m)
    std::uint32_t begin, end, left, right;  ///< members [begin, end) in tree order; children (0 = leaf)
    double quad[6];          ///< traceless quadrupole sum m (3 d d - d^2 I) about com, kg m^2: xx yy zz xy xz yz
  };

 private:
  std::vector<Node> nodes_;
  PointSet src_;                          ///< the sources in tree order
  std::vector<std::uint32_t> order_;      ///< tree position -> source index
  std::vector<std::vector<Node>> sub_;    ///< build scratch: the subtrees built in parallel
};

/// O(N^2) oracle with the same softened pair law; self as in Tree::field_at (null: no exclusions).
void direct_sum(const PointSet& sources, const PointSet& targets, const std::vector<std::int64_t>* self,
                const Options& opt, Field& out);

/// |a| per target, m/s^2.
std::vector<double> magnitudes(const Field& f);

/// Potential energy 1/2 sum m_i phi_i of a field evaluated at the sources, J.
double potential_energy(const PointSet& sources, const Field& at_sources);

}  // namespace qdstar::gravity
