// qdstar engine: per-thread accumulators of the pair loops that evaluate each pair once, for j > i
// (sph/gsph_force.hpp, and the 3D loops of sph/sph_force.hpp).
#pragma once
#include <array>
#include <cstddef>
#include <vector>

namespace qdstar::sph {

/// Per-thread accumulators for the pair loops (each pair is evaluated once, for j > i).
template <int D>
struct PairWorkspace {
  struct Acc {
    std::array<std::vector<double>, D> a;
    std::vector<double> S, vsig;
  };
  std::vector<Acc> acc;
  std::vector<double> tillotson;  ///< 3D: 1 where the particle's material is a Tillotson EOS, else 0
  void reset(int threads, std::size_t n) {
    acc.resize(static_cast<std::size_t>(threads));
    tillotson.resize(D == 3 ? n : 0);
    for (auto& t : acc) {
      for (int k = 0; k < D; ++k) t.a[k].assign(n, 0.0);
      t.S.assign(n, 0.0);
      t.vsig.assign(n, 0.0);
    }
  }
};

}  // namespace qdstar::sph
