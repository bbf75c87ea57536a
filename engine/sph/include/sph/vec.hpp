// qdstar engine: the small helpers the hydro loops share.
#pragma once
#include "core/particles.hpp"

namespace qdstar::sph {

/// a . b, summed in axis order (the order the results are pinned to).
template <int D>
inline double dot(const Vec<D>& a, const Vec<D>& b) {
  double s = 0;
  for (int k = 0; k < D; ++k) s += a[k] * b[k];
  return s;
}

/// std::min and std::max by value (the same results: b < a ? b : a and a < b ? b : a). std::min
/// returns a reference, which keeps its operands in memory inside omp simd loops and stops them
/// from vectorising.
inline double min_v(double a, double b) { return b < a ? b : a; }
inline double max_v(double a, double b) { return a < b ? b : a; }

}  // namespace qdstar::sph
