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

}  // namespace qdstar::analysis
