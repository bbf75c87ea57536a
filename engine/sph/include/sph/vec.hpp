// qdstar engine: the one vector helper the hydro loops share.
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

}  // namespace qdstar::sph
