// qdstar engine: least-squares line (see line_fit.hpp).
#include "analysis/line_fit.hpp"

#include <Eigen/Core>

namespace qdstar::analysis {

Line least_squares(const std::vector<double>& x, const std::vector<double>& y) {
  Line L;
  L.n = x.size();
  if (L.n < 2 || y.size() != L.n) return L;
  const Eigen::Map<const Eigen::ArrayXd> X(x.data(), static_cast<Eigen::Index>(L.n));
  const Eigen::Map<const Eigen::ArrayXd> Y(y.data(), static_cast<Eigen::Index>(L.n));
  L.xbar = X.mean();
  const Eigen::ArrayXd dx = X - L.xbar, dy = Y - Y.mean();
  L.sxx = dx.square().sum();
  if (!(L.sxx > 0)) return L;
  L.b = (dx * dy).sum() / L.sxx;
  L.a = Y.mean() - L.b * L.xbar;
  L.ssr = (Y - (L.a + L.b * X)).square().sum();
  if (L.n > 2) L.s2 = L.ssr / (static_cast<double>(L.n) - 2.0);
  L.valid = true;
  return L;
}

}  // namespace qdstar::analysis
