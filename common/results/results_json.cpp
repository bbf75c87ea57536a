// qdstar: the JSON mapping of results::Result (results_json.hpp).
#include "results/results_json.hpp"

#include <cmath>
#include <limits>

namespace qdstar::results {
namespace {

using json = nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json count(std::int64_t v) { return number(static_cast<double>(v)); }
json flag(bool v) { return number(v ? 1.0 : 0.0); }

/// A number of `j` (NaN when absent, null or not a number).
double num(const json& j, const char* key) {
  if (!j.is_object()) return kNaN;
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : kNaN;
}
std::int64_t integer(const json& j, const char* key) {
  const double v = num(j, key);
  return std::isfinite(v) ? static_cast<std::int64_t>(v) : 0;
}
bool truth(const json& j, const char* key) {
  if (j.is_object()) {
    const auto it = j.find(key);
    if (it != j.end() && it->is_boolean()) return it->get<bool>();
  }
  const double v = num(j, key);
  return std::isfinite(v) && v != 0;
}
bool has(const json& j, const char* key) { return j.is_object() && j.contains(key); }
std::optional<double> maybe(const json& j, const char* key) {
  if (!has(j, key)) return std::nullopt;
  return num(j, key);
}
void put(json& j, const char* key, const std::optional<double>& v) {
  if (v) j[key] = number(*v);
}

template <class T>
json array_of(const std::vector<T>& rows) {
  json a = json::array();
  for (const auto& row : rows) a.push_back(json(row));
  return a;
}
template <class T>
std::vector<T> rows_of(const json& j, const char* key) {
  std::vector<T> out;
  if (!has(j, key) || !j[key].is_array()) return out;
  for (const auto& row : j[key]) out.push_back(row.is_object() ? row.get<T>() : T{});
  return out;
}

void put_seconds(json& m, const PhaseSeconds& s) {
  m["settle_seconds"] = number(s.settle);
  m["hydro_seconds"] = number(s.hydro);
  m["gravity_seconds"] = number(s.gravity);
  m["analysis_seconds"] = number(s.analysis);
}
std::optional<PhaseSeconds> seconds_of(const json& m) {
  if (!has(m, "hydro_seconds")) return std::nullopt;
  return PhaseSeconds{num(m, "settle_seconds"), num(m, "hydro_seconds"), num(m, "gravity_seconds"),
                      num(m, "analysis_seconds")};
}

void put(json& j, json& m, const HydroResult& h) {
  m["boundary_work"] = number(h.boundary_work);
  m["cold_floor_energy"] = number(h.cold_floor_energy);
  j["provenance"]["neighbour_list_builds"] = count(h.neighbour_list_builds);  // a resumed run rebuilds its lists
  put(m, "l1_window_half_width", h.l1_window_half_width);
  put(m, "l1_window_radius", h.l1_window_radius);
  put(m, "shock_radius", h.shock_radius);
  put(m, "shock_radius_exact", h.shock_radius_exact);
  put(m, "peak_density", h.peak_density);
  put(m, "peak_density_exact", h.peak_density_exact);
}
HydroResult hydro_of(const json& j, const json& m) {
  HydroResult h;
  h.boundary_work = num(m, "boundary_work");
  h.cold_floor_energy = num(m, "cold_floor_energy");
  // In "provenance"; summaries written before it have it among the metrics.
  const json& p = has(j, "provenance") && j["provenance"].is_object() ? j["provenance"] : m;
  h.neighbour_list_builds = integer(has(p, "neighbour_list_builds") ? p : m, "neighbour_list_builds");
  h.l1_window_half_width = maybe(m, "l1_window_half_width");
  h.l1_window_radius = maybe(m, "l1_window_radius");
  h.shock_radius = maybe(m, "shock_radius");
  h.shock_radius_exact = maybe(m, "shock_radius_exact");
  h.peak_density = maybe(m, "peak_density");
  h.peak_density_exact = maybe(m, "peak_density_exact");
  return h;
}

void put(json& j, json& m, const CollisionResult& c) {
  if (const auto& o = c.outcome) {
    j["largest_remnant_mass_fraction"] = number(o->largest_remnant_mass_fraction);
    j["largest_remnant_mass_fraction_total"] = number(o->largest_remnant_mass_fraction_total);
    j["second_remnant_mass_fraction"] = number(o->second_remnant_mass_fraction);
    j["escaping_mass_fraction"] = number(o->escaping_mass_fraction);
    j["vaporised_mass_fraction"] = number(o->vaporised_mass_fraction);
    j["fragments"] = count(o->fragments);
    j["specific_impact_energy"] = number(o->specific_impact_energy);
    j["reduced_specific_impact_energy"] = number(o->reduced_specific_impact_energy);
    j["target_mass"] = number(o->target_mass);
    j["impactor_mass"] = number(o->impactor_mass);
    j["impactor_particles"] = count(o->impactor_particles);
    j["impactor_radius"] = number(o->impactor_radius);
    j["largest_remnant_converged"] = flag(o->largest_remnant_converged);
    j["cold_floor_energy_fraction"] = number(o->cold_floor_energy_fraction);
    m["vaporised_mass_fraction_peak"] = number(o->vaporised_mass_fraction_peak);
    m["hydro_end_time"] = number(o->hydro_end_time);
    m["peak_pressure"] = number(o->peak_pressure);
    m["cold_floor_energy"] = number(o->cold_floor_energy);
  }
  if (c.seconds) put_seconds(m, *c.seconds);
  if (!c.history.empty()) j["history"] = array_of(c.history);
}
CollisionResult collision_of(const json& j, const json& m) {
  CollisionResult c;
  c.history = rows_of<CollisionSample>(j, "history");
  if (has(j, "specific_impact_energy")) {
    CollisionOutcome o;
    o.largest_remnant_mass_fraction = num(j, "largest_remnant_mass_fraction");
    o.largest_remnant_mass_fraction_total = num(j, "largest_remnant_mass_fraction_total");
    o.second_remnant_mass_fraction = num(j, "second_remnant_mass_fraction");
    o.escaping_mass_fraction = num(j, "escaping_mass_fraction");
    o.vaporised_mass_fraction = num(j, "vaporised_mass_fraction");
    o.fragments = integer(j, "fragments");
    o.specific_impact_energy = num(j, "specific_impact_energy");
    o.reduced_specific_impact_energy = num(j, "reduced_specific_impact_energy");
    o.target_mass = num(j, "target_mass");
    o.impactor_mass = num(j, "impactor_mass");
    o.impactor_particles = integer(j, "impactor_particles");
    o.impactor_radius = num(j, "impactor_radius");
    o.largest_remnant_converged = truth(j, "largest_remnant_converged");
    o.cold_floor_energy_fraction = num(j, "cold_floor_energy_fraction");
    o.vaporised_mass_fraction_peak = num(m, "vaporised_mass_fraction_peak");
    o.hydro_end_time = num(m, "hydro_end_time");
    o.peak_pressure = num(m, "peak_pressure");
    o.cold_floor_energy = num(m, "cold_floor_energy");
    c.outcome = o;
  }
  c.seconds = seconds_of(m);
  return c;
}

void put(json& j, json& m, const SearchResult& s) {
  if (const auto& e = s.estimate) {
    j["resolution_limited"] = flag(e->resolution_limited);
    j["qdstar"] = number(e->qdstar);
    j["qdstar_uncertainty"] = number(e->qdstar_uncertainty);
    j["q_rd_star"] = number(e->q_rd_star);
    j["q_rd_star_uncertainty"] = number(e->q_rd_star_uncertainty);
    j["qdstar_log_fit"] = number(e->qdstar_log_fit);
    j["target_mass"] = number(e->target_mass);
    m["ls12_qdstar_c1.9"] = number(e->ls12_qdstar_c1_9);
    m["ls12_qdstar_c5"] = number(e->ls12_qdstar_c5);
    m["runs"] = count(e->runs);
  }
  if (s.seconds) put_seconds(m, *s.seconds);
  if (!s.runs.empty()) j["runs"] = array_of(s.runs);
}
SearchResult search_of(const json& j, const json& m) {
  SearchResult s;
  s.runs = rows_of<TrialRecord>(j, "runs");
  if (has(j, "qdstar")) {
    SearchEstimate e;
    e.resolution_limited = truth(j, "resolution_limited");
    e.qdstar = num(j, "qdstar");
    e.qdstar_uncertainty = num(j, "qdstar_uncertainty");
    e.q_rd_star = num(j, "q_rd_star");
    e.q_rd_star_uncertainty = num(j, "q_rd_star_uncertainty");
    e.qdstar_log_fit = num(j, "qdstar_log_fit");
    e.target_mass = num(j, "target_mass");
    e.ls12_qdstar_c1_9 = num(m, "ls12_qdstar_c1.9");
    e.ls12_qdstar_c5 = num(m, "ls12_qdstar_c5");
    e.runs = integer(m, "runs");
    s.estimate = e;
  }
  s.seconds = seconds_of(m);
  return s;
}

void put(json& j, json& m, const SphereResult& s) {
  j["rms_speed_over_escape"] = number(s.rms_speed_over_escape);
  j["radius_change"] = number(s.radius_change);
  j["outer_radius_change"] = number(s.outer_radius_change);
  j["lifted_particles"] = count(s.lifted_particles);
  j["escape_speed"] = number(s.escape_speed);
  j["crossing_time"] = number(s.crossing_time);
  j["settle_crossing_times"] = number(s.settle_crossing_times);
  j["settle_rest_speed"] = number(s.settle_rest_speed);
  m["central_pressure_model"] = number(s.central_pressure_model);
  m["settle_seconds"] = number(s.settle_seconds);
}
SphereResult sphere_of(const json& j, const json& m) {
  SphereResult s;
  s.rms_speed_over_escape = num(j, "rms_speed_over_escape");
  s.radius_change = num(j, "radius_change");
  s.outer_radius_change = num(j, "outer_radius_change");
  s.lifted_particles = integer(j, "lifted_particles");
  s.escape_speed = num(j, "escape_speed");
  s.crossing_time = num(j, "crossing_time");
  s.settle_crossing_times = num(j, "settle_crossing_times");
  s.settle_rest_speed = num(j, "settle_rest_speed");
  s.central_pressure_model = num(m, "central_pressure_model");
  s.settle_seconds = num(m, "settle_seconds");
  return s;
}

void put(json& j, json& m, const EvrardResult& e) {
  j["energy_relative_error_max"] = number(e.energy_relative_error_max);
  j["initial_total_energy"] = number(e.initial_total_energy);
  if (const auto& p = e.profiles) {
    j["profile_time"] = number(p->time);
    j["profile_l1_log_rho"] = number(p->l1_log_rho);
    j["profile_l1_v_r"] = number(p->l1_v_r);
    j["profile_l1_log_u"] = number(p->l1_log_u);
  }
  m["reference_kinetic_max"] = number(e.reference_kinetic_max);
  m["reference_thermal_max"] = number(e.reference_thermal_max);
  m["reference_potential_min"] = number(e.reference_potential_min);
  m["kinetic_max"] = number(e.kinetic_max);
  m["thermal_max"] = number(e.thermal_max);
  m["potential_min"] = number(e.potential_min);
  if (!e.history.empty()) j["history"] = array_of(e.history);
}
EvrardResult evrard_of(const json& j, const json& m) {
  EvrardResult e;
  e.history = rows_of<EnergySample>(j, "history");
  e.energy_relative_error_max = num(j, "energy_relative_error_max");
  e.initial_total_energy = num(j, "initial_total_energy");
  if (has(j, "profile_time"))
    e.profiles = EvrardProfiles{num(j, "profile_time"), num(j, "profile_l1_log_rho"), num(j, "profile_l1_v_r"),
                                num(j, "profile_l1_log_u")};
  e.reference_kinetic_max = num(m, "reference_kinetic_max");
  e.reference_thermal_max = num(m, "reference_thermal_max");
  e.reference_potential_min = num(m, "reference_potential_min");
  e.kinetic_max = num(m, "kinetic_max");
  e.thermal_max = num(m, "thermal_max");
  e.potential_min = num(m, "potential_min");
  return e;
}

bool is_collision_history(const json& j) {
  return has(j, "history") && j["history"].is_array() && !j["history"].empty() && has(j["history"][0], "phase");
}

}  // namespace

void to_json(json& j, const Result& r) {
  j = json::object();
  j["ok"] = r.ok;
  if (!r.ok || !r.error.empty()) j["error"] = r.error;
  j["steps"] = r.steps;
  if (r.particle_updates > 0) j["particle_updates"] = r.particle_updates;
  j["wall_seconds"] = number(r.wall_seconds);
  j["particles"] = r.particles;
  j["t_end"] = number(r.t_end);
  j["energy_relative_error"] = number(r.energy_relative_error);
  if (r.l1) j["l1"] = {{"density", number(r.l1->density)}, {"velocity", number(r.l1->velocity)},
                       {"pressure", number(r.l1->pressure)}};
  json m = json::object();
  j["provenance"] = {{"notes", r.provenance}};
  std::visit([&](const auto& part) {
    if constexpr (!std::is_same_v<std::decay_t<decltype(part)>, std::monostate>) put(j, m, part);
  }, r.problem);
  j["metrics"] = m;
  j["physics"] = r.physics;
}

void from_json(const json& j, Result& r) {
  r = Result{};
  if (!j.is_object()) return;
  r.ok = j.contains("ok") && j["ok"].is_boolean() && j["ok"].get<bool>();
  if (j.contains("error") && j["error"].is_string()) r.error = j["error"].get<std::string>();
  r.steps = integer(j, "steps");
  r.particle_updates = integer(j, "particle_updates");
  r.wall_seconds = num(j, "wall_seconds");
  r.particles = integer(j, "particles");
  r.t_end = num(j, "t_end");
  r.energy_relative_error = num(j, "energy_relative_error");
  if (has(j, "l1") && j["l1"].is_object())
    r.l1 = L1Error{num(j["l1"], "density"), num(j["l1"], "velocity"), num(j["l1"], "pressure")};
  if (has(j, "physics") && j["physics"].is_array())
    for (const auto& s : j["physics"]) if (s.is_string()) r.physics.push_back(s.get<std::string>());
  if (has(j, "provenance") && j["provenance"].is_object() && has(j["provenance"], "notes") && j["provenance"]["notes"].is_array())
    for (const auto& s : j["provenance"]["notes"]) if (s.is_string()) r.provenance.push_back(s.get<std::string>());
  const json m = has(j, "metrics") && j["metrics"].is_object() ? j["metrics"] : json::object();
  if (has(j, "specific_impact_energy") || is_collision_history(j)) r.problem = collision_of(j, m);
  else if (has(j, "runs") || has(j, "qdstar")) r.problem = search_of(j, m);
  else if (has(j, "rms_speed_over_escape")) r.problem = sphere_of(j, m);
  else if (has(j, "initial_total_energy")) r.problem = evrard_of(j, m);
  else if (has(m, "boundary_work") || has(m, "neighbour_list_builds")) r.problem = hydro_of(j, m);
}

void to_json(json& j, const TrialRecord& t) {
  j = {{"q", number(t.q)},
       {"q_r", number(t.q_r)},
       {"largest_remnant_mass_fraction", number(t.largest_remnant_mass_fraction)},
       {"largest_remnant_mass_fraction_total", number(t.largest_remnant_mass_fraction_total)},
       {"second_remnant_mass_fraction", number(t.second_remnant_mass_fraction)},
       {"impactor_particles", number(t.impactor_particles)},
       {"ok", flag(t.ok)},
       {"wall_seconds", number(t.wall_seconds)},
       {"energy_relative_error", number(t.energy_relative_error)}};
}
void from_json(const json& j, TrialRecord& t) {
  t.q = num(j, "q");
  t.q_r = num(j, "q_r");
  t.largest_remnant_mass_fraction = num(j, "largest_remnant_mass_fraction");
  t.largest_remnant_mass_fraction_total = num(j, "largest_remnant_mass_fraction_total");
  t.second_remnant_mass_fraction = num(j, "second_remnant_mass_fraction");
  t.impactor_particles = num(j, "impactor_particles");
  t.ok = truth(j, "ok");
  t.wall_seconds = num(j, "wall_seconds");
  t.energy_relative_error = num(j, "energy_relative_error");
}

void to_json(json& j, const CollisionSample& s) {
  j = {{"t", number(s.t)},
       {"phase", number(s.phase)},
       {"largest_remnant_mass_fraction", number(s.largest_remnant_mass_fraction)},
       {"second_remnant_mass_fraction", number(s.second_remnant_mass_fraction)},
       {"escaping_mass_fraction", number(s.escaping_mass_fraction)},
       {"vaporised_mass_fraction", number(s.vaporised_mass_fraction)},
       {"fragments", count(s.fragments)},
       {"kinetic_energy_fraction", number(s.kinetic_energy_fraction)}};
}
void from_json(const json& j, CollisionSample& s) {
  s.t = num(j, "t");
  s.phase = static_cast<int>(integer(j, "phase"));
  s.largest_remnant_mass_fraction = num(j, "largest_remnant_mass_fraction");
  s.second_remnant_mass_fraction = num(j, "second_remnant_mass_fraction");
  s.escaping_mass_fraction = num(j, "escaping_mass_fraction");
  s.vaporised_mass_fraction = num(j, "vaporised_mass_fraction");
  s.fragments = integer(j, "fragments");
  s.kinetic_energy_fraction = num(j, "kinetic_energy_fraction");
}

void to_json(json& j, const EnergySample& s) {
  j = {{"t", number(s.t)}, {"kinetic", number(s.kinetic)}, {"thermal", number(s.thermal)},
       {"potential", number(s.potential)}, {"total", number(s.total)}};
}
void from_json(const json& j, EnergySample& s) {
  s = EnergySample{num(j, "t"), num(j, "kinetic"), num(j, "thermal"), num(j, "potential"), num(j, "total")};
}

}  // namespace qdstar::results
