// qdstar engine: exp(x) as straight-line arithmetic (no call, no branch), so that the kernel loops
// that use it vectorise. Cody & Waite reduction x = k ln2 + r, |r| <= ln2/2, then a degree-13 Taylor
// polynomial for e^r (truncation below 2e-17 relative) and 2^k built in the exponent bits. Within
// 1 ulp of std::exp on [-700, 700] (tests/engine/sph/test_kernel.cpp); outside that range it is not
// meant to be used (the kernels call it for x in [-9, 0]).
#pragma once
#include <bit>
#include <cstdint>

namespace qdstar::sph {

inline double exp_arith(double x) {
  constexpr double kLog2e = 1.4426950408889634;
  constexpr double kLn2Hi = 6.93147180369123816490e-01, kLn2Lo = 1.90821492927058770002e-10;
  constexpr double kShift = 6755399441055744.0;  // 1.5 * 2^52: adding it rounds to an integer in the low bits
  const double kd = x * kLog2e + kShift;
  const double k = kd - kShift;
  const double r = (x - k * kLn2Hi) - k * kLn2Lo;
  // e^r = sum r^n / n!, n <= 13, by Horner.
  double p = 1.0 / 6227020800.0;
  p = p * r + 1.0 / 479001600.0;
  p = p * r + 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  // 2^k: the low bits of kd hold k (two's complement); k + 1023 shifted into the exponent field.
  const std::uint64_t bits = (std::bit_cast<std::uint64_t>(kd) + 1023u) << 52;
  return p * std::bit_cast<double>(bits);
}

}  // namespace qdstar::sph
