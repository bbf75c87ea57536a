// qdstar engine: the remnant analysis samples of a collision (docs/physics.md, section 10b,
// "Fragments and remnants").
#include "sim/remnant_history.hpp"

#include <algorithm>
#include <cstdint>

#include "core/error.hpp"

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

results::CollisionSample collision_sample(double t, int phase, const analysis::RemnantStats& st, double Mt, double vap,
                                          double ke) {
  results::CollisionSample s;
  s.t = t;
  s.phase = phase;
  s.largest_remnant_mass_fraction = st.largest_mass / Mt;
  s.second_remnant_mass_fraction = st.second_mass / Mt;
  s.escaping_mass_fraction = st.escaping_mass / Mt;
  s.vaporised_mass_fraction = vap;
  s.fragments = static_cast<std::int64_t>(st.fragments);
  s.kinetic_energy_fraction = ke;
  return s;
}

bool outcome_steady(const std::vector<results::CollisionSample>& h, double t, double window, double tol,
                    std::size_t min_samples) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300}, ke_sum = 0;
  std::size_t n = 0;
  for (const auto& s : h) {
    if (s.phase != 1 || s.t < t - window * (1 + 1e-9)) continue;
    const double v[3] = {s.largest_remnant_mass_fraction, s.escaping_mass_fraction, s.kinetic_energy_fraction};
    for (int k = 0; k < 3; ++k) { lo[k] = std::min(lo[k], v[k]); hi[k] = std::max(hi[k], v[k]); }
    ke_sum += v[2];
    ++n;
  }
  if (n < min_samples) return false;
  return hi[0] - lo[0] < tol && hi[1] - lo[1] < tol && hi[2] - lo[2] < tol * ke_sum / static_cast<double>(n);
}

std::map<std::string, double> checkpoint_row(const results::CollisionSample& s) {
  return {{"t", s.t},
          {"kinetic_energy_fraction", s.kinetic_energy_fraction},
          {"phase", static_cast<double>(s.phase)},
          {"largest_remnant_mass_fraction", s.largest_remnant_mass_fraction},
          {"second_remnant_mass_fraction", s.second_remnant_mass_fraction},
          {"escaping_mass_fraction", s.escaping_mass_fraction},
          {"fragments", static_cast<double>(s.fragments)},
          {"vaporised_mass_fraction", s.vaporised_mass_fraction}};
}

results::CollisionSample sample_of_row(const std::map<std::string, double>& row) {
  const auto get = [&](const char* k) {
    const auto it = row.find(k);
    if (it == row.end()) throw NumericalFailure(std::string("checkpoint: history sample without ") + k);
    return it->second;
  };
  results::CollisionSample s;
  s.t = get("t");
  s.phase = static_cast<int>(get("phase"));
  s.largest_remnant_mass_fraction = get("largest_remnant_mass_fraction");
  s.second_remnant_mass_fraction = get("second_remnant_mass_fraction");
  s.escaping_mass_fraction = get("escaping_mass_fraction");
  s.vaporised_mass_fraction = get("vaporised_mass_fraction");
  s.fragments = static_cast<std::int64_t>(get("fragments"));
  s.kinetic_energy_fraction = get("kinetic_energy_fraction");
  return s;
}

}  // namespace qdstar::sim
