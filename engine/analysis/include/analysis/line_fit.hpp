// qdstar engine: the straight-line least-squares fit y = a + b x shared by the Q_D* search
// (M_lr/M_t against Q near 1/2) and the Benz & Asphaug gravity-regime fit (log Q_D* against log R).
#pragma once
#include <cstddef>
#include <limits>
#include <vector>

namespace qdstar::analysis {

/// Least-squares line y = a + b x with what the delta method needs.
struct Line {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double a = kNaN, b = kNaN;  ///< intercept, slope (units of y and y/x)
  double xbar = kNaN;         ///< mean x
  double sxx = 0;             ///< sum (x - xbar)^2
  double s2 = kNaN;           ///< residual variance SSR/(n-2) (NaN for n = 2)
  double ssr = kNaN;          ///< sum of squared residuals
  std::size_t n = 0;
  bool valid = false;         ///< n >= 2 and distinct x
};

/// The ordinary least-squares line through (x_i, y_i): b = sum dx dy / sum dx^2 about the means.
Line least_squares(const std::vector<double>& x, const std::vector<double>& y);

/// The vertex of the parabola through three equally spaced samples (y_minus, y_0, y_plus) at offsets
/// -1, 0, +1: its offset from the middle sample, in sample spacings, clamped to [-1/2, 1/2] (0 where
/// the samples do not curve down). The Sedov shock radius is read from the peak of the radial
/// density profile this way, not as a bin centre.
inline double parabola_peak_offset(double y_minus, double y0, double y_plus) {
  const double curvature = y_minus - 2.0 * y0 + y_plus;
  if (!(curvature < 0)) return 0.0;
  const double off = 0.5 * (y_minus - y_plus) / curvature;
  return off < -0.5 ? -0.5 : off > 0.5 ? 0.5 : off;
}

}  // namespace qdstar::analysis
