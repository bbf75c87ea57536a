// qdstar engine (used inside neighbors/ only): the distance filter of the neighbour-list build, one
// branch-free loop over a tree leaf's candidates, compiled for AVX-512, AVX2+FMA and baseline x86-64
// and picked at run time (GCC target_clones), so one binary uses the widest vectors there are.
#pragma once
#include <cstddef>
#include <cstdint>

namespace qdstar::neighbors::detail {

/// A leaf's candidate neighbours in contiguous arrays: x[k][m] the wrapped position (m) on axis k,
/// r[m] the search radius (m); box[k] the period of axis k (m), 0 for an open axis.
struct CandidateView {
  int dim = 3;
  const double* x[3] = {nullptr, nullptr, nullptr};
  const double* r = nullptr;
  std::size_t size = 0;
  double box[3] = {0, 0, 0};
};

/// keep[m] = 1 where |xi - x_m| < ri (gather) or < max(ri, r_m) (symmetric), nearest periodic image,
/// else 0; returns how many are kept. xi[k]: the member's wrapped position, ri its search radius (m).
std::size_t select_within(const CandidateView& c, const double* xi, double ri, bool symmetric,
                          std::uint8_t* keep);

/// Writes the ids of the kept candidates to out, in order, and returns how many; out has room for
/// c.size entries (the loop stores every id and advances only past the kept ones: no branches).
std::size_t compact(const std::uint32_t* id, const std::uint8_t* keep, std::size_t size, std::uint32_t* out);

}  // namespace qdstar::neighbors::detail

namespace qdstar::neighbors::detail {

/// Sorts key[0..size) by its upper 32 bits (a particle index below 2^index_bits), stably, by LSD radix
/// passes of 11 bits; tmp is scratch of at least size entries.
void sort_by_index(std::uint64_t* key, std::uint64_t* tmp, std::size_t size, int index_bits);

}  // namespace qdstar::neighbors::detail
