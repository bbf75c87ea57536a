// qdstar engine: the equilibrium sphere (docs/physics.md, section 10b, "Bodies"): a settled body
// evolved undamped; its rms speed over the escape speed and its radius change measure the settling.
#include <algorithm>
#include <cmath>

#include "sim/body_driver.hpp"
#include "sim/snapshot.hpp"

namespace qdstar::sim::detail {

Result run_sphere(const Ctx& c, const scene::Sphere& sp) {
  Result r;
  const auto t0 = Clock::now();
  const auto b = target_body(c, sp.body);
  const eos::Material mat = material_of(sp.body.material);
  eos::MaterialTable mats;
  mats.add(mat);
  const double cs = sound_speed(mat.till), t_cross = 2 * sp.body.radius / cs;
  const double t_end = c.sc.t_end_given ? c.sc.t_end : sp.crossing_times * t_cross;
  Simulation<3> sim(b->particles, Domain<3>{}, std::move(mats), c.sc.solver, c.eta, extras_of(c));
  sim.initialise();
  sim.set_energy_scale(std::abs(sim.potential_energy()));
  r.particles = static_cast<std::int64_t>(b->particles.size());
  const double v_esc = std::sqrt(2 * c.grav.G * b->mass / sp.body.radius);
  auto radii = [&](double& rmax, double& rrms) {
    const auto& p = sim.particles();
    rmax = 0; rrms = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double rr = std::sqrt(p.x[0][i] * p.x[0][i] + p.x[1][i] * p.x[1][i] + p.x[2][i] * p.x[2][i]);
      rmax = std::max(rmax, rr);
      rrms += rr * rr;
    }
    rrms = std::sqrt(rrms / static_cast<double>(p.size()));
  };
  double rmax0, rrms0;
  radii(rmax0, rrms0);
  c.obs.on_snapshot(make_snapshot(sim));
  double vrms_max = 0;
  try {
    while (sim.time() < t_end * (1 - 1e-12)) {
      const double dt = sim.step(t_end - sim.time(), 1e-9 * t_end);
      const auto& p = sim.particles();
      double v2 = 0;
      for (std::size_t i = 0; i < p.size(); ++i) v2 += p.v[0][i] * p.v[0][i] + p.v[1][i] * p.v[1][i] + p.v[2][i] * p.v[2][i];
      vrms_max = std::max(vrms_max, std::sqrt(v2 / static_cast<double>(p.size())));
      c.obs.on_progress(Progress{sim.steps(), sim.time(), dt, t_end, sim.energy_relative_error(), since(t0)});
      if (c.obs.should_stop()) throw NumericalFailure("cancelled");
    }
    r.ok = true;
  } catch (const NumericalFailure& e) {
    r.ok = false;
    r.error = e.what();
  }
  c.obs.on_snapshot(make_snapshot(sim));
  double rmax1, rrms1;
  radii(rmax1, rrms1);
  std::int64_t lifted = 0;
  const auto& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double rr = std::sqrt(p.x[0][i] * p.x[0][i] + p.x[1][i] * p.x[1][i] + p.x[2][i] * p.x[2][i]);
    if (rr > rmax0 + 0.5 * b->spacing) ++lifted;
  }
  record_end(r, sim);
  auto& out = r.as<results::SphereResult>();
  out.rms_speed_over_escape = vrms_max / v_esc;
  out.radius_change = (rrms1 - rrms0) / rrms0;
  out.outer_radius_change = (rmax1 - rmax0) / rmax0;
  out.lifted_particles = lifted;
  out.escape_speed = v_esc;
  out.crossing_time = t_cross;
  out.settle_crossing_times = b->settle_time / t_cross;
  out.settle_rest_speed = b->rest_speed;
  out.central_pressure_model = b->central_pressure;
  out.settle_seconds = b->settle_wall;
  r.physics.push_back("self-gravity: on (tree, theta " + fmt(c.grav.theta) + ")");
  r.physics.push_back("body: " + std::to_string(p.size()) + " particles, settled " +
                      (b->settle_time > 0 ? describe_settling(*b, mat) : std::string("no")) + ", then evolved undamped for " +
                      fmt(r.t_end) + " s (" + fmt(r.t_end / t_cross) + " crossing times 2R/c)");
  r.wall_seconds = since(t0);
  return r;
}

}  // namespace qdstar::sim::detail
