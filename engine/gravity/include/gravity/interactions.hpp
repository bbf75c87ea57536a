// qdstar engine (used inside gravity/ only): the interaction list of one target group, gathered into
// contiguous arrays (structure of arrays), and the branch-free loops that apply it to the group's
// targets (docs/physics.md, section 10b). The loops are compiled for AVX-512, AVX2+FMA and baseline
// x86-64 and picked at run time (GCC target_clones), so one binary uses the widest vectors there are.
// Units: SI (positions and h in m, masses kg, quadrupoles kg m^2, accelerations m/s^2, phi J/kg).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace qdstar::gravity::detail {

/// Cells used whole: centre of mass, mass and traceless quadrupole (xx yy zz xy xz yz) per cell.
struct CellList {
  std::vector<double> x, y, z, m, qxx, qyy, qzz, qxy, qxz, qyz;
  std::size_t size() const { return m.size(); }
  void clear() {
    for (auto* v : {&x, &y, &z, &m, &qxx, &qyy, &qzz, &qxy, &qxz, &qyz}) v->clear();
  }
};

/// Source particles met one by one: position, mass, softening length (for points beyond every
/// target's softening range, h is not read).
struct PartList {
  std::vector<double> x, y, z, m, h;
  std::size_t size() const { return m.size(); }
  void clear() {
    for (auto* v : {&x, &y, &z, &m, &h}) v->clear();
  }
};

/// The targets of one group and their sums divided by G: a / G (kg/m^2), phi / G (kg/m).
struct Targets {
  std::vector<double> x, y, z, h;
  std::vector<std::int64_t> skip;  ///< per target: position in the PartList of its own source, or -1
  std::vector<double> ax, ay, az, phi;
  std::size_t size() const { return x.size(); }
  void resize(std::size_t n) {
    for (auto* v : {&x, &y, &z, &h, &ax, &ay, &az, &phi}) v->assign(n, 0.0);
    skip.assign(n, -1);
  }
};

/// Adds monopole + quadrupole of every cell to every target:
///   phi += M/r + (d.Q.d)/(2 r^5),  a += -M d/r^3 + Q d/r^5 - (5/2)(d.Q.d) d/r^7,  d = x_target - com.
void add_cells(const CellList& c, Targets& t);

/// Adds the Newtonian pull of every point mass (all beyond 3 h_ij of every target): phi += m/r,
/// a += -m d/r^3.
void add_points(const PartList& p, Targets& t);

/// Adds the softened pull of every particle (softening.hpp, pair length h_ij = (h_i + h_j)/2) to every
/// target, except each target's own source (skip).
void add_particles(const PartList& p, Targets& t);

}  // namespace qdstar::gravity::detail
