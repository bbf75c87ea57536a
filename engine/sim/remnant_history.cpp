// qdstar engine: the remnant analysis samples of a collision (docs/physics.md, section 10b).
#include "sim/remnant_history.hpp"

#include <algorithm>

namespace qdstar::sim {

double vapour_fraction(const Particles<3>& p, const eos::MaterialTable& mats) {
  double mv = 0, mt = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& t = mats[p.mat[i]].till;
    const double f = std::clamp((p.u[i] - t.u_iv) / (t.u_cv - t.u_iv), 0.0, 1.0);
    mv += p.m[i] * f;
    mt += p.m[i];
  }
  return mv / mt;
}

void add_sample(Result& r, double t, const char* phase, const analysis::RemnantStats& st, double Mt, double vap,
                double ke) {
  r.history.push_back({{"t", t},
                       {"kinetic_energy_fraction", ke},
                       {"phase", phase[0] == 'h' ? 1.0 : 2.0},
                       {"largest_remnant_mass_fraction", st.largest_mass / Mt},
                       {"second_remnant_mass_fraction", st.second_mass / Mt},
                       {"escaping_mass_fraction", st.escaping_mass / Mt},
                       {"fragments", static_cast<double>(st.fragments)},
                       {"vaporised_mass_fraction", vap}});
}


bool outcome_steady(const std::vector<std::map<std::string, double>>& h, double t, double window, double tol,
                    std::size_t min_samples) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300}, ke_sum = 0;
  std::size_t n = 0;
  const char* keys[3] = {"largest_remnant_mass_fraction", "escaping_mass_fraction", "kinetic_energy_fraction"};
  for (const auto& s : h) {
    if (s.at("phase") != 1.0 || s.at("t") < t - window * (1 + 1e-9)) continue;
    for (int k = 0; k < 3; ++k) { lo[k] = std::min(lo[k], s.at(keys[k])); hi[k] = std::max(hi[k], s.at(keys[k])); }
    ke_sum += s.at(keys[2]);
    ++n;
  }
  if (n < min_samples) return false;
  return hi[0] - lo[0] < tol && hi[1] - lo[1] < tol && hi[2] - lo[2] < tol * ke_sum / static_cast<double>(n);
}

}  // namespace qdstar::sim
