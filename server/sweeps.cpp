// qdstar server: sweeps. A grid request expands into one Q_D* search scene per point (materials x
// radii x speeds x angles x particles, in that order); each scene is checked as a job is, and an
// error names the grid's own list and index (grid.speeds[1]), not the derived scene.
#include <cstring>

#include <google/protobuf/util/json_util.h>

#include "jobs.hpp"
#include "records.hpp"
#include "storage/sha256.hpp"
#include "validation.hpp"

namespace qdstar::server {
namespace {

namespace pb = google::protobuf;

std::string json_text(const pb::Message& m) {
  std::string out;
  pb::util::JsonPrintOptions o;
  o.preserve_proto_field_names = true;
  (void)pb::util::MessageToJsonString(m, &out, o);
  return out;
}

}  // namespace

v1::SubmitSweepResponse JobManager::submit_sweep(const Caller& who, const v1::SubmitSweepRequest& req) {
  if (draining_) throw ApiError{grpc::StatusCode::UNAVAILABLE, "the server is draining; submit again later"};
  if (req.name().size() > 128) invalid("name", "at most 128 characters");
  check_key_priority_labels(req.idempotency_key(), req.priority(), req.labels());
  std::vector<v1::Scene> scenes;
  if (req.has_grid()) {
    const auto& g = req.grid();
    auto need = [](int n, const char* f) { if (n == 0) invalid(std::string("grid.") + f, "at least one value"); };
    need(g.target_radii_size(), "target_radii");
    need(g.materials_size(), "materials");
    need(g.speeds_size(), "speeds");
    need(g.angles_degrees_size(), "angles_degrees");
    need(g.particles_size(), "particles");
    const std::size_t points = static_cast<std::size_t>(g.target_radii_size()) * g.materials_size() * g.speeds_size() *
                               g.angles_degrees_size() * g.particles_size();
    if (points > 1000) invalid("grid", "at most 1000 points (got " + std::to_string(points) + ")");
    for (int m = 0; m < g.materials_size(); ++m)
      for (int r = 0; r < g.target_radii_size(); ++r)
        for (int s = 0; s < g.speeds_size(); ++s)
          for (int a = 0; a < g.angles_degrees_size(); ++a)
            for (int n = 0; n < g.particles_size(); ++n) {
              v1::Scene sc;
              sc.set_dimension(3);
              if (g.has_solver()) *sc.mutable_solver() = g.solver();
              if (g.has_physics()) *sc.mutable_physics() = g.physics();
              auto* q = sc.mutable_qdstar();
              q->mutable_target()->set_radius(g.target_radii(r));
              q->mutable_target()->set_material(g.materials(m));
              if (g.particles(n) > 2'000'000'000LL || g.particles(n) < 0)
                invalid("grid.particles[" + std::to_string(n) + "]",
                        "must be in [20, 2e7] (got " + std::to_string(g.particles(n)) + ")");
              q->mutable_target()->set_particles(static_cast<int>(g.particles(n)));
              q->set_speed(g.speeds(s));
              q->set_angle_degrees(g.angles_degrees(a));
              if (!g.impactor_material().empty()) q->set_impactor_material(g.impactor_material());
              if (g.has_max_runs()) q->set_max_runs(g.max_runs());
              scenes.push_back(sc);
            }
  } else if (req.has_list()) {
    if (req.list().scenes_size() == 0) invalid("list.scenes", "at least one scene");
    if (req.list().scenes_size() > 1000) invalid("list.scenes", "at most 1000 scenes");
    for (const auto& s : req.list().scenes()) scenes.push_back(s);
  } else {
    invalid("points", "a sweep needs a grid or a list");
  }
  std::vector<storage::JobRecord> jobs;
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    if (req.has_grid()) {
      // Errors name the grid's own list and index (grid.speeds[1]), not the derived scene.
      try {
        check_scene(scenes[i], "");
      } catch (ApiError& e) {
        const auto& g = req.grid();
        const std::size_t np = g.particles_size(), na = g.angles_degrees_size(), ns = g.speeds_size(),
                          nr = g.target_radii_size();
        const std::size_t n = i % np, a = (i / np) % na, sp = (i / (np * na)) % ns, r = (i / (np * na * ns)) % nr,
                          m = i / (np * na * ns * nr);
        const std::pair<const char*, std::string> map[] = {
            {"qdstar.target.radius", "grid.target_radii[" + std::to_string(r) + "]"},
            {"qdstar.target.material", "grid.materials[" + std::to_string(m) + "]"},
            {"qdstar.target.particles", "grid.particles[" + std::to_string(n) + "]"},
            {"qdstar.speed", "grid.speeds[" + std::to_string(sp) + "]"},
            {"qdstar.angle_degrees", "grid.angles_degrees[" + std::to_string(a) + "]"},
            {"qdstar.impactor_material", "grid.impactor_material"},
            {"qdstar.max_runs", "grid.max_runs"},
            {"solver.", "grid.solver."},
            {"physics.", "grid.physics."}};
        for (const auto& [from, to] : map)
          if (e.message.rfind(from, 0) == 0) { e.message = to + e.message.substr(std::strlen(from)); break; }
        throw;
      }
    } else {
      const std::string field = "list.scenes[" + std::to_string(i) + "]";
      if (scenes[i].problem_case() != v1::Scene::kQdstar) invalid(field, "each sweep point is a Q_D* search (a scene with qdstar)");
      check_scene(scenes[i], field);
    }
    jobs.push_back(new_record(scenes[i], "", req.priority(), req.labels()));
  }
  storage::SweepRecord sw;
  sw.id = new_id("sweep-");
  sw.name = req.name();
  sw.request_json = json_text(req);
  sw.request_hash = storage::sha256_hex(sw.request_json);
  sw.idempotency_key = req.idempotency_key();
  sw.priority = req.priority();
  sw.owner = who.user;  // its search jobs are theirs too
  for (const auto& [k, v] : req.labels()) sw.labels[k] = v;
  check_disk();
  bool existing = false;
  const auto stored = guarded([&] { return store_->submit_sweep(sw, jobs, existing, cfg_.max_jobs_per_user); });
  if (!existing)
    for (const auto& id : stored.job_ids) advance_search(id);
  v1::SubmitSweepResponse out;
  out.set_existing(existing);
  *out.mutable_sweep() = get_sweep(who, stored.id);
  return out;
}

v1::Sweep JobManager::get_sweep(const Caller& who, const std::string& id) {
  check_id(id);
  const auto rec = guarded([&] { return store_->get_sweep(id); });
  if (!rec || !who.may_see(rec->owner)) throw ApiError{grpc::StatusCode::NOT_FOUND, "no sweep " + id};
  std::vector<storage::JobRecord> jobs;
  for (const auto& jid : rec->job_ids)
    if (auto j = store_->get_job(jid)) jobs.push_back(*j);
  return to_proto(*rec, jobs);
}

v1::ListSweepsResponse JobManager::list_sweeps(const Caller& who, const v1::ListSweepsRequest& req) {
  if (req.page_size() < 0 || req.page_size() > 1000) invalid("page_size", "must be in [0, 1000]");
  std::vector<std::string> states;
  for (int s : req.states()) {
    if (s <= 0 || s > 5) invalid("states", "unknown state " + std::to_string(s));
    states.push_back(state_name(static_cast<v1::State>(s)));
  }
  std::string next;
  const auto sweeps = guarded([&] { return store_->list_sweeps(states, req.page_size() ? req.page_size() : 100, req.page_token(), next, who.scope()); });
  v1::ListSweepsResponse out;
  for (const auto& s : sweeps) *out.add_sweeps() = get_sweep(who, s.id);
  out.set_next_page_token(next);
  return out;
}

v1::Sweep JobManager::cancel_sweep(const Caller& who, const std::string& id) {
  const v1::Sweep s = get_sweep(who, id);
  for (const auto& jid : s.job_ids()) {
    try { (void)cancel_job(who, jid); } catch (const ApiError& e) {
      if (e.code != grpc::StatusCode::FAILED_PRECONDITION) throw;
    }
  }
  store_->refresh_sweep(id);
  return get_sweep(who, id);
}

}  // namespace qdstar::server
