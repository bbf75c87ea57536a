// qdstar server: QueryCurve. The stored Q_D* points of a material, speed and angle, the BA99
// gravity-regime fit and the reference laws (both computed by engine/analysis/qdstar_curve).
#include <algorithm>
#include <cmath>

#include "analysis/qdstar_curve.hpp"
#include "eos/eos.hpp"
#include "jobs.hpp"
#include "validation.hpp"

namespace qdstar::server {

v1::QdstarCurve JobManager::curve(const Caller& who, const v1::QueryCurveRequest& req) {
  if (req.material().empty()) invalid("material", "required (e.g. basalt)");
  if (req.material().size() > 64) invalid("material", "at most 64 characters (got " + std::to_string(req.material().size()) + ")");
  if (!(req.speed() > 0) || !(req.speed() <= 1e5)) invalid("speed", "must be in (0, 1e5] m/s");
  if (!(req.angle_degrees() >= 0) || !(req.angle_degrees() < 90)) invalid("angle_degrees", "must be in [0, 90)");
  if (req.particles() < 0) invalid("particles", "must be >= 0 (0 = all resolutions)");
  const double tol = req.tolerance() > 0 ? req.tolerance() : 1e-6;
  if (!(tol < 0.5)) invalid("tolerance", "must be in (0, 0.5)");
  const auto pts = guarded([&] { return store_->query_points(req.material(), req.speed(), req.angle_degrees(), req.particles(), tol, who.scope()); });
  // Each point's next-lower resolution, looked up among every stored resolution of the same target.
  const auto all = req.particles() > 0
                       ? guarded([&] { return store_->query_points(req.material(), req.speed(), req.angle_degrees(), 0, tol, who.scope()); })
                       : pts;
  std::vector<double> all_radius;
  std::vector<long long> all_particles;
  std::vector<std::string> all_impactor;
  for (const auto& p : all) {
    all_radius.push_back(p.target_radius);
    all_particles.push_back(p.particles);
    all_impactor.push_back(p.impactor_material);
  }
  const std::vector<long> lower = analysis::next_lower_resolution(all_radius, all_particles, all_impactor);
  const auto lower_of = [&](const storage::QdstarPoint& p) -> const storage::QdstarPoint* {
    for (std::size_t i = 0; i < all.size(); ++i)
      if (all[i].job_id == p.job_id) return lower[i] >= 0 ? &all[static_cast<std::size_t>(lower[i])] : nullptr;
    return nullptr;
  };
  v1::QdstarCurve out;
  for (const auto& p : pts) {
    auto* c = out.add_points();
    c->set_impactor_material(p.impactor_material);
    if (const auto* lo = lower_of(p); lo && lo->qdstar > 0 && p.qdstar > 0) {
      c->set_resolution_change(p.qdstar / lo->qdstar - 1.0);
      c->set_lower_particles(lo->particles);
    }
    c->set_target_radius(p.target_radius);
    c->set_qdstar(p.qdstar);
    c->set_qdstar_uncertainty(p.qdstar_uncertainty);
    c->set_q_rd_star(p.q_rd_star);
    c->set_q_rd_star_uncertainty(p.q_rd_star_uncertainty);
    c->set_particles(p.particles);
    c->set_speed(p.speed);
    c->set_angle_degrees(p.angle_degrees);
    c->set_material(p.material);
    c->set_job_id(p.job_id);
    c->set_status(p.status);
    c->set_runs(p.runs);
  }
  // The fit uses the converged points when they span two radii; resolution-limited estimates
  // (from fewer runs, at the low-Q end of whole-particle impactors) only when there is no other choice.
  auto fit_of = [&](bool converged_only) {
    std::vector<double> radius, qdstar;
    double rho0 = 0;
    for (const auto& p : pts)
      if (p.qdstar > 0 && p.target_radius > 0 && (!converged_only || p.status == "converged")) {
        radius.push_back(p.target_radius);
        qdstar.push_back(p.qdstar);
        rho0 = p.rho0;
      }
    return analysis::ba99_gravity_fit(radius, qdstar, rho0);
  };
  std::string terms = "gravity";
  analysis::Ba99GravityFit fit = fit_of(true);
  if (!fit.valid) {
    fit = fit_of(false);
    terms = "gravity (including resolution-limited points)";
  }
  if (fit.valid) {
    auto* f = out.mutable_fit();
    f->set_terms(terms);
    f->set_b(fit.b);
    f->set_rho0(fit.rho0);
    f->set_b_coefficient(fit.B);
    f->set_rms_log_residual(fit.rms_log_residual);
    f->set_b_uncertainty(fit.b_uncertainty);
  }
  // Reference laws, sampled for the client's plot: LS12 for the query's material (its reference
  // density; else the stored points'), speed and angle, an impactor of the same density.
  eos::Material mat;
  double rho = eos::named_material(req.material(), mat) ? mat.till.rho0 : 0;
  double r_top = 1e6;
  for (const auto& p : pts) {
    r_top = std::max(r_top, p.target_radius);
    if (rho <= 0) rho = p.rho0;
  }
  for (const auto& law : analysis::reference_laws(rho, req.speed(), req.angle_degrees(), r_top)) {
    auto* r = out.add_references();
    r->set_label(law.label);
    r->set_style(law.style);
    for (std::size_t i = 0; i < law.target_radius.size(); ++i) {
      r->add_target_radius(law.target_radius[i]);
      r->add_qdstar(law.qdstar[i]);
    }
  }
  return out;
}

}  // namespace qdstar::server
