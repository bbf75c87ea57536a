// qdstar engine: the Evrard (1988) collapse, G = M = R = 1 (docs/physics.md, section 10b, "Evrard
// collapse"), compared with the 1D reference of analysis/evrard_reference.hpp.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "analysis/evrard_reference.hpp"
#include "scene/bodies.hpp"
#include "scene/builders.hpp"
#include "sim/body_driver.hpp"
#include "sim/snapshot.hpp"

namespace qdstar::sim::detail {

Result run_evrard(const Ctx& c, const scene::Evrard& ev) {
  Result r;
  auto& res = r.as<results::EvrardResult>();
  const auto t0 = Clock::now();
  const auto pts = scene::evrard_cloud(ev.particles);
  const double m = 1.0 / static_cast<double>(pts.size());
  eos::Material gas;
  gas.name = "ideal_gas";
  gas.ideal.gamma = 5.0 / 3.0;
  eos::MaterialTable mats;
  mats.add(gas);
  Particles<3> p;
  for (const auto& x : pts) {
    const double rr = std::max(std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]), 1e-3);
    const double rho = 1 / (2 * std::numbers::pi * rr);
    p.push({x[0], x[1], x[2]}, {0, 0, 0}, m, rho, 0.05, c.eta * std::cbrt(m / rho), 0);
  }
  Extras ex = extras_of(c);
  ex.grav.G = 1;
  ex.gravity = true;
  ex.softening = 0.01;  // fixed, 1% of the cloud radius (adaptive softening would not conserve energy)
  const double t_end = c.sc.t_end_given ? c.sc.t_end : 3.0;
  Simulation<3> sim(std::move(p), Domain<3>{}, std::move(mats), c.sc.solver, c.eta, ex);
  sim.initialise();
  r.particles = static_cast<std::int64_t>(pts.size());
  c.obs.on_snapshot(make_snapshot(sim));
  double next = 0, emax = 0;
  // The 1D reference (analysis/evrard_reference.hpp, 1000 shells) at t = 0.8, the time at which
  // the literature compares profiles, and its energies.
  constexpr double kProfileTime = 0.8;
  const bool compare = t_end >= kProfileTime;
  const auto ref = analysis::evrard_reference(1000, compare ? std::vector<double>{kProfileTime} : std::vector<double>{},
                                              std::min(t_end, 3.0), 0.05);
  bool compared = false;
  auto compare_profiles = [&] {
    // Mass-weighted L1 over all particles of log10 rho, v_r and log10 u against the reference at
    // each particle's radius.
    const auto& pr = ref.profiles.front();
    const auto& q = sim.particles();
    double l_rho = 0, l_v = 0, l_u = 0, mass = 0;
    for (std::size_t i = 0; i < q.size(); ++i) {
      const double rr = std::sqrt(q.x[0][i] * q.x[0][i] + q.x[1][i] * q.x[1][i] + q.x[2][i] * q.x[2][i]);
      const double vr = rr > 0 ? (q.x[0][i] * q.v[0][i] + q.x[1][i] * q.v[1][i] + q.x[2][i] * q.v[2][i]) / rr : 0;
      l_rho += q.m[i] * std::abs(std::log10(q.rho[i] / pr.at(pr.rho, rr)));
      l_v += q.m[i] * std::abs(vr - pr.at(pr.v, rr));
      l_u += q.m[i] * std::abs(std::log10(q.u[i] / pr.at(pr.u, rr)));
      mass += q.m[i];
    }
    res.profiles = results::EvrardProfiles{kProfileTime, l_rho / mass, l_v / mass, l_u / mass};
    compared = true;
  };
  auto sample = [&] {
    res.history.push_back(
        {sim.time(), sim.kinetic_energy(), sim.internal_energy(), sim.potential_energy(), sim.total_energy()});
  };
  try {
    int out = 1;
    while (sim.time() < t_end * (1 - 1e-12)) {
      if (sim.time() >= next - 1e-12 * t_end) { sample(); next += 0.05; }
      const double t_out = t_end * out / c.sc.snapshots;
      double t_next = std::min(t_out, next);
      if (compare && !compared) t_next = std::min(t_next, kProfileTime);
      const double dt = sim.step(t_next - sim.time(), 1e-9 * t_end);
      emax = std::max(emax, sim.energy_relative_error());
      if (compare && !compared && sim.time() >= kProfileTime * (1 - 1e-12)) compare_profiles();
      if (sim.time() >= t_out * (1 - 1e-12)) { c.obs.on_snapshot(make_snapshot(sim)); ++out; }
      c.obs.on_progress(Progress{sim.steps(), sim.time(), dt, t_end, sim.energy_relative_error(), since(t0)});
      if (c.obs.should_stop()) throw NumericalFailure("cancelled");
    }
    sample();
    r.ok = true;
  } catch (const NumericalFailure& e) {
    r.ok = false;
    r.error = e.what();
  }
  record_end(r, sim);
  res.energy_relative_error_max = emax;
  res.initial_total_energy = res.history.empty() ? 0 : res.history.front().total;
  // The reference's energy extremes, beside the run's (history: kinetic, thermal, potential).
  double k_ref = 0, th_ref = 0, w_ref = 0, k_run = 0, th_run = 0, w_run = 0;
  for (const auto& e : ref.energy) { k_ref = std::max(k_ref, e.kinetic); th_ref = std::max(th_ref, e.thermal); w_ref = std::min(w_ref, e.potential); }
  for (const auto& h : res.history) { k_run = std::max(k_run, h.kinetic); th_run = std::max(th_run, h.thermal); w_run = std::min(w_run, h.potential); }
  res.reference_kinetic_max = k_ref;
  res.reference_thermal_max = th_ref;
  res.reference_potential_min = w_ref;
  res.kinetic_max = k_run;
  res.thermal_max = th_run;
  res.potential_min = w_run;
  r.physics.push_back("self-gravity: on (G = 1, tree, theta " + fmt(c.grav.theta) + ", kernel softening)");
  r.physics.push_back("Evrard cloud: " + std::to_string(pts.size()) +
                      " equal-mass particles, HCP lattice stretched to rho = 1/(2 pi r), u = 0.05, gamma = 5/3");
  r.physics.push_back(std::string("reference: 1D Lagrangian solution with 1000 shells (energy error ") +
                      fmt(ref.energy_relative_error, 2) + (compared ? "); profiles compared at t = 0.8" : ")"));
  r.wall_seconds = since(t0);
  return r;
}

}  // namespace qdstar::sim::detail
