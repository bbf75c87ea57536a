// qdstar engine: the vectorised distance filter of the neighbour-list build (select.hpp).
#include "neighbors/select.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace qdstar::neighbors::detail {
namespace {

template <int D, bool Symmetric>
[[gnu::always_inline]] inline std::size_t select_d(const CandidateView& c, const double* xi, double ri,
                                                   std::uint8_t* keep) {
  double box[D], x0[D];
  const double* xp[D];
  for (int k = 0; k < D; ++k) {
    // An open axis gets an infinite period: min(d, inf - d) = d.
    box[k] = c.box[k] > 0 ? c.box[k] : std::numeric_limits<double>::infinity();
    x0[k] = xi[k];
    xp[k] = c.x[k];
  }
  const double* rp = c.r;
  const double ri2 = ri * ri;
  std::size_t count = 0;
#pragma omp simd reduction(+ : count)
  for (std::size_t m = 0; m < c.size; ++m) {
    double r2 = 0;
    for (int k = 0; k < D; ++k) {
      double d = std::abs(x0[k] - xp[k][m]);
      d = std::min(d, box[k] - d);  // nearest periodic image
      r2 += d * d;
    }
    double rr2 = ri2;
    if constexpr (Symmetric) rr2 = std::max(ri2, rp[m] * rp[m]);
    const std::uint8_t in = r2 < rr2 ? 1 : 0;
    keep[m] = in;
    count += in;
  }
  return count;
}

template <int D>
[[gnu::always_inline]] inline std::size_t select_dim(const CandidateView& c, const double* xi, double ri, bool symmetric, std::uint8_t* keep) {
  return symmetric ? select_d<D, true>(c, xi, ri, keep) : select_d<D, false>(c, xi, ri, keep);
}

}  // namespace

[[gnu::target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")]]
std::size_t select_within(const CandidateView& c, const double* xi, double ri, bool symmetric,
                          std::uint8_t* keep) {
  switch (c.dim) {
    case 1: return select_dim<1>(c, xi, ri, symmetric, keep);
    case 2: return select_dim<2>(c, xi, ri, symmetric, keep);
    default: return select_dim<3>(c, xi, ri, symmetric, keep);
  }
}

std::size_t compact(const std::uint32_t* id, const std::uint8_t* keep, std::size_t size, std::uint32_t* out) {
  std::size_t k = 0;
  for (std::size_t m = 0; m < size; ++m) {
    out[k] = id[m];
    k += keep[m];
  }
  return k;
}

}  // namespace qdstar::neighbors::detail

namespace qdstar::neighbors::detail {

void sort_by_index(std::uint64_t* key, std::uint64_t* tmp, std::size_t size, int index_bits) {
  constexpr int kDigit = 11;
  constexpr std::size_t kBins = std::size_t{1} << kDigit;
  std::uint32_t count[kBins];
  std::uint64_t *src = key, *dst = tmp;
  for (int shift = 32; shift < 32 + index_bits; shift += kDigit) {
    std::fill(count, count + kBins, 0u);
    for (std::size_t m = 0; m < size; ++m) ++count[(src[m] >> shift) & (kBins - 1)];
    std::uint32_t sum = 0;
    for (std::size_t b = 0; b < kBins; ++b) {
      const std::uint32_t c = count[b];
      count[b] = sum;
      sum += c;
    }
    for (std::size_t m = 0; m < size; ++m) dst[count[(src[m] >> shift) & (kBins - 1)]++] = src[m];
    std::swap(src, dst);
  }
  if (src != key) std::copy(src, src + size, key);
}

}  // namespace qdstar::neighbors::detail
