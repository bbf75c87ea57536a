// qdstar engine: which particles a pass updates when particles take individual time steps
// (docs/physics.md section 6b, individual time steps). The passes take a StepSet pointer; nullptr
// means every particle, with the pass's one dt.
#pragma once
#include <cstddef>
#include <cstdint>

namespace qdstar::sph {

struct StepSet {
  const std::uint8_t* active = nullptr;  ///< 1 where the pass updates the particle; nullptr: all
  const double* dt = nullptr;            ///< each particle's own step, s; nullptr: the pass's dt
  /// Force passes: evaluate each active particle's pairs from its own side over its whole list, not
  /// each pair once for both (cheaper where fewer than half of the particles are active).
  bool gather = false;
  bool on(std::size_t i) const { return active == nullptr || active[i] != 0; }
  double step(std::size_t i, double dt_pass) const { return dt ? dt[i] : dt_pass; }
};

/// True where a pass updates particle i (set may be nullptr: every particle).
inline bool updates(const StepSet* set, std::size_t i) { return set == nullptr || set->on(i); }

}  // namespace qdstar::sph
