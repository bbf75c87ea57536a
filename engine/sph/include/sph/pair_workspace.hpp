// qdstar engine: per-thread accumulators of the pair loops that evaluate each pair once, for j > i
// (sph/gsph_force.hpp, and the 3D loops of sph/sph_force.hpp).
#pragma once
#include <algorithm>
#include <array>
#include <cstddef>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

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
  /// The threads a pair loop runs on (OpenMP's maximum; 1 without OpenMP).
  static int max_threads() {
#ifdef _OPENMP
    return omp_get_max_threads();
#else
    return 1;
#endif
  }
  /// The calling thread's accumulators (inside the loop's parallel region).
  Acc& mine() {
#ifdef _OPENMP
    return acc[static_cast<std::size_t>(omp_get_thread_num())];
#else
    return acc.front();
#endif
  }
  /// The threads' sums for particle i: acceleration component k (m/s^2), S, the largest vsig (m/s;
  /// at least `floor`).
  double a(int k, std::size_t i) const {
    double s = 0;
    for (const auto& t : acc) s += t.a[static_cast<std::size_t>(k)][i];
    return s;
  }
  double S(std::size_t i) const {
    double s = 0;
    for (const auto& t : acc) s += t.S[i];
    return s;
  }
  double vsig(std::size_t i, double floor) const {
    double v = floor;
    for (const auto& t : acc) v = std::max(v, t.vsig[i]);
    return v;
  }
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
