// qdstar engine: the Q_D* search driver (docs/physics.md, section 10b, "Q_D* search"):
// analysis::next_step() picks each impactor; the bodies come from the cache.
#include "sim/search.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "analysis/scaling.hpp"
#include "scene/bodies.hpp"
#include "sim/body_driver.hpp"

namespace qdstar::sim {

using detail::fmt;
using detail::material_of;

SearchPlan search_plan(const scene::Scene& sc) {
  const auto& qs = std::get<scene::QdstarSearch>(sc.problem);
  const eos::Material mt = material_of(qs.target.material);
  const double G = gravity::Options{}.G;
  const double Mt = scene::hydrostatic_profile(mt.till, qs.target.radius, G).total_mass();
  const double v = qs.speed, angle = qs.angle_degrees * std::numbers::pi / 180;
  SearchPlan plan;
  plan.spec.target_mass = Mt;
  plan.spec.speed = v;
  plan.spec.q_quantum = 0.5 * (Mt / qs.target.particles) * v * v / Mt;
  plan.ls12_c19 = analysis::ls12_qdstar_target(qs.target.radius, mt.till.rho0, v, angle, 1.9, 0.36);
  plan.ls12_c5 = analysis::ls12_qdstar_target(qs.target.radius, mt.till.rho0, v, angle, 5.0, 0.37);
  plan.spec.q_guess = qs.q_first > 0 ? qs.q_first : plan.ls12_c5;
  plan.spec.max_runs = qs.max_runs;
  plan.spec.tolerance = qs.tolerance;
  plan.rho0 = mt.till.rho0;
  plan.first_line = "Q_D* search: first trial at " +
                    (qs.q_first > 0 ? fmt(qs.q_first) + " J/kg (" + (qs.q_first_source.empty() ? "q_first" : qs.q_first_source) +
                                          "; the Leinhardt & Stewart (2012) c* = 5 prediction is " + fmt(plan.ls12_c5) + " J/kg)"
                                    : "the Leinhardt & Stewart (2012) c* = 5 prediction " + fmt(plan.ls12_c5) + " J/kg") +
                    "; impactors of whole particles (Q quantum " + fmt(plan.spec.q_quantum) + " J/kg); stop at 2 window runs on "
                    "each side of 1/2, or 3 within " + fmt(100 * qs.tolerance) + "% (1 sigma)";
  return plan;
}

scene::Scene search_trial(const scene::Scene& sc, double q) {
  const auto& qs = std::get<scene::QdstarSearch>(sc.problem);
  scene::Scene out = sc;
  scene::Collision col;
  col.target = qs.target;
  col.impactor.material = qs.impactor_material.empty() ? qs.target.material : qs.impactor_material;
  col.mass_ratio = 2 * q / (qs.speed * qs.speed);  // M_p / M_t from Q = M_p v^2 / (2 M_t)
  col.speed = qs.speed;
  col.angle_degrees = qs.angle_degrees;
  out.problem = col;
  return out;
}

analysis::Trial trial_of(const Result& collision, bool ok) {
  const auto* cr = collision.get<results::CollisionResult>();
  if (!cr || !cr->outcome) return {0.0, 0.0, 0.0, 0.0, ok};
  const auto& o = *cr->outcome;
  return {o.specific_impact_energy, o.reduced_specific_impact_energy, o.largest_remnant_mass_fraction,
          o.largest_remnant_mass_fraction_total, ok};
}

results::TrialRecord trial_record(const Result& r) {
  results::TrialRecord t;
  const auto* cr = r.get<results::CollisionResult>();
  if (cr && cr->outcome) {
    const auto& o = *cr->outcome;
    t.q = o.specific_impact_energy;
    t.q_r = o.reduced_specific_impact_energy;
    t.largest_remnant_mass_fraction = o.largest_remnant_mass_fraction;
    t.largest_remnant_mass_fraction_total = o.largest_remnant_mass_fraction_total;
    t.second_remnant_mass_fraction = o.second_remnant_mass_fraction;
    t.impactor_particles = static_cast<double>(o.impactor_particles);
  }
  t.ok = r.ok;
  t.wall_seconds = r.wall_seconds;
  t.energy_relative_error = r.energy_relative_error;
  return t;
}

void search_fields(const SearchPlan& plan, const analysis::Decision& d, std::size_t runs, Result& r) {
  const auto& e = d.estimate;
  r.physics.push_back("Q_D* search: " + d.reason);
  // A resolution-limited search (no whole-particle impactor left where the next run should be)
  // completes with the estimate of its runs (analysis::next_step: the window fit, else the bracket),
  // marked as such; any other stop without an estimate fails.
  const bool limited = d.kind == analysis::Decision::Kind::kFailed &&
                       d.reason.find("resolution-limited") != std::string::npos && std::isfinite(e.qdstar) && e.qdstar > 0;
  r.ok = d.kind == analysis::Decision::Kind::kDone || limited;
  if (!r.ok) r.error = "Q_D* search failed: " + d.reason;
  results::SearchEstimate est;
  est.resolution_limited = limited;
  est.qdstar = e.qdstar;
  est.qdstar_uncertainty = e.qdstar_uncertainty;
  est.q_rd_star = e.q_rd_star;
  est.q_rd_star_uncertainty = e.q_rd_star_uncertainty;
  est.qdstar_log_fit = e.qdstar_log_fit;
  est.target_mass = plan.spec.target_mass;
  est.ls12_qdstar_c1_9 = plan.ls12_c19;
  est.ls12_qdstar_c5 = plan.ls12_c5;
  est.runs = static_cast<std::int64_t>(runs);
  r.as<results::SearchResult>().estimate = est;
}

namespace detail {

Result run_search(const Ctx& c, const scene::QdstarSearch& qs) {
  Result r;
  const auto t0 = Clock::now();
  const auto tb = target_body(c, qs.target);  // settled before the first trial, timed as settling
  const SearchPlan plan = search_plan(c.sc);
  const analysis::SearchSpec& spec = plan.spec;
  std::vector<analysis::Trial> trials;
  double settle = since(t0), hydro = 0, grav = 0, ana = 0;
  r.physics.push_back(plan.first_line);
  analysis::Decision d;
  for (;;) {
    d = analysis::next_step(spec, trials);
    if (d.kind != analysis::Decision::Kind::kRun) break;
    const scene::Scene trial = search_trial(c.sc, d.next_q);
    CollisionRun cr = run_collision(c, std::get<scene::Collision>(trial.problem));
    settle += cr.settle_wall;
    hydro += cr.hydro_wall;
    grav += cr.gravity_wall;
    ana += cr.analysis_wall;
    trials.push_back(trial_of(cr.r, cr.r.ok));
    r.as<results::SearchResult>().runs.push_back(trial_record(cr.r));
    r.steps += cr.r.steps;
    r.particles = std::max(r.particles, cr.r.particles);
    r.energy_relative_error = std::max(r.energy_relative_error, cr.r.energy_relative_error);
    if (!cr.r.ok) r.physics.push_back("run " + std::to_string(trials.size()) + " failed: " + cr.r.error);
    if (r.physics.size() < 8 && cr.r.ok) {
      const std::string run = "run " + std::to_string(trials.size()) + " ";
      for (const auto& s : cr.r.physics) if (s.rfind("hydro phase", 0) == 0) r.physics.push_back(run + s);
      for (const auto& s : cr.r.provenance) if (s.rfind("hydro phase", 0) == 0) r.provenance.push_back(run + s);
    }
    if (c.obs.should_stop()) { r.ok = false; r.error = "cancelled"; return r; }
  }
  search_fields(plan, d, trials.size(), r);
  r.as<results::SearchResult>().seconds = results::PhaseSeconds{settle, hydro, grav, ana};
  r.wall_seconds = since(t0);
  return r;
}

}  // namespace detail
}  // namespace qdstar::sim
