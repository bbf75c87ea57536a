// qdstar server: the job manager (see jobs.hpp).
#include "jobs.hpp"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "analysis/scaling.hpp"
#include "convert.hpp"
#include "core/error.hpp"
#include "eos/eos.hpp"
#include "records.hpp"
#include "results/results_json.hpp"
#include "sim/run.hpp"
#include "storage/checkpoint_io.hpp"
#include "storage/disk_body_cache.hpp"
#include "storage/sha256.hpp"
#include "storage/snapshot_writer.hpp"
#include "storage/summary.hpp"

#ifndef QDSTAR_VERSION
#define QDSTAR_VERSION "unknown"
#endif

namespace qdstar::server {
namespace {

using Clock = std::chrono::steady_clock;
namespace pb = google::protobuf;

std::string new_id(const char* prefix) {
  thread_local std::mt19937_64 rng{std::random_device{}() ^ static_cast<std::uint64_t>(Clock::now().time_since_epoch().count())};
  char buf[32];
  std::snprintf(buf, sizeof buf, "%s%016llx", prefix, static_cast<unsigned long long>(rng()));
  return buf;
}

[[noreturn]] void invalid(const std::string& field, const std::string& why) {
  throw ApiError{grpc::StatusCode::INVALID_ARGUMENT, field + ": " + why};
}

ApiError from_store(const storage::StoreError& e) {
  using C = storage::StoreError::Code;
  switch (e.code) {
    case C::kNotFound: return {grpc::StatusCode::NOT_FOUND, e.what()};
    case C::kAlreadyExists: return {grpc::StatusCode::ALREADY_EXISTS, e.what()};
    case C::kResourceExhausted: return {grpc::StatusCode::RESOURCE_EXHAUSTED, e.what()};
    case C::kFailedPrecondition: return {grpc::StatusCode::FAILED_PRECONDITION, e.what()};
    default: return {grpc::StatusCode::INTERNAL, e.what()};
  }
}

/// Runs `f`, turning store errors into ApiError.
template <class F>
auto guarded(F&& f) {
  try {
    return f();
  } catch (const storage::StoreError& e) {
    throw from_store(e);
  } catch (const std::invalid_argument& e) {
    throw ApiError{grpc::StatusCode::INVALID_ARGUMENT, e.what()};
  }
}

void check_key_priority_labels(const std::string& key, int priority,
                               const pb::Map<std::string, std::string>& labels) {
  if (key.size() > 128) invalid("idempotency_key", "at most 128 characters (got " + std::to_string(key.size()) + ")");
  if (priority < -1000 || priority > 1000) invalid("priority", "must be in [-1000, 1000] (got " + std::to_string(priority) + ")");
  if (labels.size() > 32) invalid("labels", "at most 32 labels (got " + std::to_string(labels.size()) + ")");
  for (const auto& [k, v] : labels) {
    if (k.empty() || k.size() > 64) invalid("labels", "keys must have 1 to 64 characters (got \"" + k.substr(0, 80) + "\")");
    if (v.size() > 256) invalid("labels[" + k + "]", "values have at most 256 characters (got " + std::to_string(v.size()) + ")");
  }
}

std::string json_text(const pb::Message& m) {
  std::string out;
  pb::util::JsonPrintOptions o;
  o.preserve_proto_field_names = true;
  (void)pb::util::MessageToJsonString(m, &out, o);
  return out;
}


/// Observer of a job on a worker: progress to the hub (and the store once a second), snapshots to
/// the job's directory, checkpoints every checkpoint_seconds (or when asked to stop), stop on a
/// cancel or a drain.
class JobObserver final : public sim::Observer {
 public:
  /// `trials_done`: for a search's trial, the search's finished trials (its progress is shown on
  /// the search too).
  JobObserver(JobManager& m, const storage::JobRecord& job, std::filesystem::path dir,
              std::function<bool()> stop, std::size_t first_snapshot, int trials_done)
      : m_(m), job_(job), dir_(std::move(dir)), stop_(std::move(stop)), trials_done_(trials_done),
        writer_(dir_, {"qdstar", QDSTAR_VERSION, job.scene_json}, first_snapshot) {
    last_cp_ = last_store_ = Clock::now();
  }

  void on_progress(const sim::Progress& p) override {
    v1::Progress& g = progress_;
    g.set_step(p.step);
    g.set_time(p.t);
    g.set_dt(p.dt);
    g.set_t_end(p.t_end);
    // Fraction done: t/t_end, except that body scenes map their phases onto consecutive ranges
    // (settle 0-15%, hydro 15-75%, gravity-only 75-100%, each from where the phase began), so the
    // fraction never goes back.
    const std::string phase = p.phase;
    if (phase != phase_) { phase_ = phase; phase_t0_ = phase == "gravity" ? p.t : 0.0; }
    double f = p.t_end > phase_t0_ && std::isfinite(p.t_end) ? std::clamp((p.t - phase_t0_) / (p.t_end - phase_t0_), 0.0, 1.0) : 0.0;
    if (phase == "settle") f = 0.15 * f;
    else if (phase == "hydro") f = 0.15 + 0.6 * f;
    else if (phase == "gravity") f = 0.75 + 0.25 * f;
    f = std::max(f, g.fraction());
    g.set_fraction(f);
    g.set_wall_seconds(p.wall_seconds);
    g.set_eta_seconds(f > 1e-6 ? p.wall_seconds * (1 - f) / f : -1);
    g.set_energy_relative_error(p.energy_relative_error);
    g.set_phase(p.phase);
    if (p.largest_remnant_mass_fraction >= 0) g.set_largest_remnant_mass_fraction(p.largest_remnant_mass_fraction);
    // Stalled: dt 1e4 below the median of the first 20 steps (taken once).
    if (early_dt_.size() < 20) {
      early_dt_.push_back(p.dt);
      if (early_dt_.size() == 20) {
        std::nth_element(early_dt_.begin(), early_dt_.begin() + 10, early_dt_.end());
        dt_median_ = early_dt_[10];
      }
    } else {
      g.set_stalled(p.dt > 0 && p.dt < 1e-4 * dt_median_);
    }
    const auto now = Clock::now();
    if (now - last_pub_ > std::chrono::milliseconds(200)) {
      m_.hub().publish(job_.id, &g);
      if (!job_.parent_id.empty()) {
        // The search shows its running trial: trials done plus this one's fraction, over the four
        // window runs a search needs at least.
        v1::Progress sp = g;
        sp.set_phase("search: trial " + std::to_string(trials_done_ + 1));
        sp.set_trials_done(trials_done_);
        sp.set_fraction(std::min(0.95, (trials_done_ + f) / std::max(4.0, trials_done_ + 1.0)));
        sp.set_eta_seconds(-1);
        m_.hub().publish(job_.parent_id, &sp);
      }
      last_pub_ = now;
    }
    if (now - last_store_ > std::chrono::seconds(5)) {
      try { m_.store().set_progress(job_.id, progress_to_json(g)); } catch (...) {}
      last_store_ = now;
    }
  }

  void on_snapshot(const sim::Snapshot& s) override {
    if (error_) return;
    try {
      const auto path = writer_.write(s);
      m_.store().add_snapshot(job_.id, std::filesystem::relative(path, m_.config().data).string());
    } catch (const std::exception& e) {
      error_ = std::string("writing snapshot: ") + e.what();
    }
  }

  bool want_checkpoint() override {
    return stop_() || Clock::now() - last_cp_ > std::chrono::duration<double>(m_.config().checkpoint_seconds);
  }

  void on_checkpoint(const sim::Checkpoint& cp) override {
    last_cp_ = Clock::now();
    try {
      // The snapshots written so far: a resumed run numbers its next snapshot after them.
      sim::Checkpoint c = cp;
      c.scalars["server.snapshots"] = static_cast<double>(writer_.files().size());
      storage::write_checkpoint_hdf5(dir_ / "checkpoint.h5", c, {"qdstar", QDSTAR_VERSION, job_.scene_json});
      m_.store().set_checkpoint(job_.id, std::filesystem::relative(dir_ / "checkpoint.h5", m_.config().data).string());
      checkpoints_++;
    } catch (const std::exception& e) {
      // A failed checkpoint does not stop the run; the previous one (if any) stays valid.
      try { m_.store().add_event(job_.id, "message", std::string("checkpoint failed: ") + e.what()); } catch (...) {}
    }
  }

  bool should_stop() override { return error_.has_value() || stop_(); }

  const std::optional<std::string>& error() const { return error_; }
  const v1::Progress& progress() const { return progress_; }
  std::string last_snapshot() const {
    return writer_.files().empty() ? "" : writer_.files().back().filename().string();
  }

 private:
  JobManager& m_;
  const storage::JobRecord& job_;
  std::filesystem::path dir_;
  std::function<bool()> stop_;
  int trials_done_ = 0;
  std::string phase_;
  double phase_t0_ = 0;  ///< simulated time at which the current phase began, s
  storage::SnapshotWriter writer_;
  v1::Progress progress_;
  std::vector<double> early_dt_;
  double dt_median_ = 0;  ///< median dt of the first 20 steps, s
  std::optional<std::string> error_;
  Clock::time_point last_cp_, last_store_, last_pub_{};
  int checkpoints_ = 0;
};

/// A search's summary "runs" entry from a trial's stored summary.
results::TrialRecord run_entry(const nlohmann::json& s, bool ok) {
  auto get = [&](const char* k) { return s.contains(k) && s[k].is_number() ? s[k].get<double>() : std::numeric_limits<double>::quiet_NaN(); };
  return {get("specific_impact_energy"), get("reduced_specific_impact_energy"), get("largest_remnant_mass_fraction"),
          get("largest_remnant_mass_fraction_total"), get("second_remnant_mass_fraction"), get("impactor_particles"),
          ok, get("wall_seconds"), get("energy_relative_error")};
}

}  // namespace

// ---- Hub ------------------------------------------------------------------------------------------

void Hub::publish(const std::string& id, const v1::Progress* progress, const std::string& message) {
  {
    std::lock_guard<std::mutex> lk(mu_);
    Entry& e = entries_[id];
    e.version = ++version_;
    if (progress) e.progress = *progress;
    if (!message.empty()) {
      e.messages.emplace_back(e.version, message);
      if (e.messages.size() > 64) e.messages.erase(e.messages.begin());
    }
  }
  cv_.notify_all();
}

std::uint64_t Hub::wait(std::uint64_t seen, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lk(mu_);
  cv_.wait_for(lk, timeout, [&] { return version_ > seen; });
  return version_;
}

std::uint64_t Hub::version() const { std::lock_guard<std::mutex> lk(mu_); return version_; }

std::uint64_t Hub::version(const std::string& id) const {
  std::lock_guard<std::mutex> lk(mu_);
  const auto it = entries_.find(id);
  return it == entries_.end() ? 0 : it->second.version;
}

std::optional<v1::Progress> Hub::progress(const std::string& id) const {
  std::lock_guard<std::mutex> lk(mu_);
  const auto it = entries_.find(id);
  return it == entries_.end() ? std::nullopt : it->second.progress;
}

std::vector<std::string> Hub::messages(const std::string& id, std::uint64_t& cursor) const {
  std::lock_guard<std::mutex> lk(mu_);
  std::vector<std::string> out;
  const auto it = entries_.find(id);
  if (it == entries_.end()) return out;
  for (const auto& [v, m] : it->second.messages)
    if (v > cursor) { out.push_back(m); cursor = v; }
  return out;
}

void Hub::wake_all() {
  { std::lock_guard<std::mutex> lk(mu_); ++version_; }
  cv_.notify_all();
}

// ---- JobManager -----------------------------------------------------------------------------------

JobManager::JobManager(ServeConfig config) : cfg_(std::move(config)) {
  if (cfg_.workers < 1 || cfg_.workers > 256) throw std::runtime_error("workers must be in [1, 256]");
  std::filesystem::create_directories(cfg_.data / "jobs");
  store_ = std::make_unique<storage::Store>(cfg_.data / "qdstar.sqlite");
  bodies_ = std::make_unique<storage::DiskBodyCache>(cfg_.data / "bodies");
  const auto requeued = store_->requeue_all_running("the server stopped while the job ran; it resumes from its last checkpoint");
  if (!requeued.empty()) std::fprintf(stderr, "qdstard: %zu job(s) requeued after a restart\n", requeued.size());
}

JobManager::~JobManager() {
  stopping_ = true;
  draining_ = true;
  notify_workers();
  hub_.wake_all();
  for (auto& t : workers_) if (t.joinable()) t.join();
}

void JobManager::start() {
  // Searches left unfinished by a previous process: their next trial may not be queued yet.
  std::string token;
  storage::JobFilter f;
  f.kind = "qdstar";
  f.states = {storage::kQueued, storage::kRunning};
  for (;;) {
    std::string next;
    const auto jobs = store_->list_jobs(f, 1000, token, next);
    for (const auto& j : jobs) advance_search(j.id);
    if (next.empty()) break;
    token = next;
  }
  for (int i = 0; i < cfg_.workers; ++i) workers_.emplace_back([this, i] { worker_loop(i); });
}

void JobManager::notify_workers() {
  { std::lock_guard<std::mutex> lk(work_mu_); }
  work_cv_.notify_all();
}

void JobManager::drain() {
  draining_ = true;
  stopping_ = true;
  notify_workers();
  hub_.wake_all();
  const auto deadline = Clock::now() + std::chrono::duration<double>(cfg_.drain_seconds);
  while (running_ > 0 && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (running_ == 0) {
    for (auto& t : workers_) if (t.joinable()) t.join();
  } else {
    std::fprintf(stderr, "qdstard: %d job(s) did not stop within %g s; they resume at the next start\n",
                 running_.load(), cfg_.drain_seconds);
    for (auto& t : workers_) if (t.joinable()) t.detach();
  }
  workers_.clear();
}

void JobManager::worker_loop(int) {
  while (!stopping_) {
    std::optional<storage::JobRecord> job;
    try {
      job = store_->claim_next();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "qdstard: claiming a job: %s\n", e.what());
    }
    if (!job) {
      std::unique_lock<std::mutex> lk(work_mu_);
      work_cv_.wait_for(lk, std::chrono::milliseconds(500));
      continue;
    }
    ++running_;
    run_job(*job);
    --running_;
  }
}

void JobManager::check_scene(const v1::Scene& scene, const std::string& field) const {
  const std::string pre = field.empty() ? "" : field + ".";
  if (scene.problem_case() == v1::Scene::PROBLEM_NOT_SET) invalid(field, "a scene needs exactly one problem (shock_tube, collision, qdstar, ...)");
  if (scene.name().size() > 256) invalid(pre + "name", "at most 256 characters (got " + std::to_string(scene.name().size()) + ")");
  try {
    scene::validate(to_engine(scene));
  } catch (const InvalidInput& e) {
    invalid(field.empty() ? e.field() : field + "." + e.field(), std::string(e.what()).substr(e.field().size() + 2));
  }
  const auto n = scene_particles(scene);
  if (n > cfg_.max_particles) {
    const std::string kind = scene_kind(scene);
    const std::string where = kind == "collision" || kind == "qdstar" ? kind + ".target.particles"
                              : kind == "sphere"                      ? "sphere.body.particles"
                                                                      : kind + ".particles";
    throw ApiError{grpc::StatusCode::RESOURCE_EXHAUSTED,
                   pre + where + ": the scene needs about " + std::to_string(n) + " particles; this server allows at most " +
                       std::to_string(cfg_.max_particles) + " per job (--max-particles)"};
  }
}

storage::JobRecord JobManager::new_record(const v1::Scene& scene, const std::string& key, int priority,
                                          const pb::Map<std::string, std::string>& labels) {
  storage::JobRecord r;
  r.id = new_id("job-");
  r.kind = scene_kind(scene);
  r.scene_json = canonical_json(scene);
  r.scene_hash = storage::sha256_hex(r.scene_json);
  r.idempotency_key = key;
  r.priority = priority;
  for (const auto& [k, v] : labels) r.labels[k] = v;
  r.particles = scene_particles(scene);
  r.runs_on_worker = r.kind != "qdstar";
  return r;
}

v1::SubmitJobResponse JobManager::submit_job(const v1::SubmitJobRequest& req) {
  if (draining_) throw ApiError{grpc::StatusCode::UNAVAILABLE, "the server is draining; submit again later"};
  if (!req.has_scene()) invalid("scene", "required");
  check_key_priority_labels(req.idempotency_key(), req.priority(), req.labels());
  check_scene(req.scene(), "scene");
  storage::JobRecord rec = new_record(req.scene(), req.idempotency_key(), req.priority(), req.labels());
  const auto res = guarded([&] { return store_->submit_job(rec, cfg_.max_queued); });
  v1::SubmitJobResponse out;
  out.set_existing(res.existing);
  if (!res.existing) {
    if (res.job.kind == "qdstar") advance_search(res.job.id);
    else notify_workers();
    hub_.publish(res.job.id, nullptr);
  }
  *out.mutable_job() = get_job(res.job.id, false);
  return out;
}

v1::SubmitSweepResponse JobManager::submit_sweep(const v1::SubmitSweepRequest& req) {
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
  for (const auto& [k, v] : req.labels()) sw.labels[k] = v;
  bool existing = false;
  const auto stored = guarded([&] { return store_->submit_sweep(sw, jobs, existing); });
  if (!existing)
    for (const auto& id : stored.job_ids) advance_search(id);
  v1::SubmitSweepResponse out;
  out.set_existing(existing);
  *out.mutable_sweep() = get_sweep(stored.id);
  return out;
}

v1::Job JobManager::get_job(const std::string& id, bool events) {
  if (id.empty()) invalid("id", "required");
  const auto rec = guarded([&] { return store_->get_job(id); });
  if (!rec) throw ApiError{grpc::StatusCode::NOT_FOUND, "no job " + id};
  std::vector<storage::EventRecord> ev;
  if (events) ev = store_->events(id);
  v1::Job j = to_proto(*rec, true, events ? &ev : nullptr);
  if (rec->state == storage::kRunning)
    if (auto p = hub_.progress(id)) *j.mutable_progress() = *p;
  if (rec->kind == "qdstar") {
    storage::JobFilter f;
    f.parent_id = id;
    std::string next;
    for (const auto& c : store_->list_jobs(f, 1000, "", next)) j.add_children(c.id);
  }
  return j;
}

v1::ListJobsResponse JobManager::list_jobs(const v1::ListJobsRequest& req) {
  if (req.page_size() < 0 || req.page_size() > 1000) invalid("page_size", "must be in [0, 1000]");
  storage::JobFilter f;
  for (int s : req.states()) {
    if (s <= 0 || s > 5) invalid("states", "unknown state " + std::to_string(s));
    f.states.push_back(state_name(static_cast<v1::State>(s)));
  }
  f.kind = req.kind();
  f.sweep_id = req.sweep_id();
  f.parent_id = req.parent_id();
  for (const auto& [k, v] : req.labels()) f.labels[k] = v;
  std::string next;
  const auto jobs = guarded([&] { return store_->list_jobs(f, req.page_size() ? req.page_size() : 100, req.page_token(), next); });
  v1::ListJobsResponse out;
  for (const auto& j : jobs) {
    v1::Job pj = to_proto(j, false);
    if (j.state == storage::kRunning)
      if (auto p = hub_.progress(j.id)) *pj.mutable_progress() = *p;
    // Lists carry the headline numbers of finished jobs, not the whole summary.
    if (!j.summary_json.empty()) {
      const auto s = nlohmann::json::parse(j.summary_json, nullptr, false);
      if (s.is_object()) {
        nlohmann::json brief;
        for (const char* k : {"largest_remnant_mass_fraction", "qdstar", "qdstar_uncertainty", "specific_impact_energy",
                              "energy_relative_error", "wall_seconds", "ok"})
          if (s.contains(k)) brief[k] = s[k];
        (void)pb::util::JsonStringToMessage(brief.dump(), pj.mutable_summary());
      }
    }
    *out.add_jobs() = std::move(pj);
  }
  out.set_next_page_token(next);
  return out;
}

v1::Job JobManager::cancel_job(const std::string& id) {
  if (id.empty()) invalid("id", "required");
  const auto rec = guarded([&] { return store_->request_cancel(id); });
  if (rec.state == storage::kRunning) {
    if (rec.kind == "qdstar") {
      // A search: cancel its unfinished trials, then the search itself.
      std::lock_guard<std::mutex> lk(search_mu_);
      storage::JobFilter f;
      f.parent_id = id;
      std::string next;
      for (const auto& c : store_->list_jobs(f, 1000, "", next))
        if (!storage::is_final_state(c.state)) {
          try { (void)store_->request_cancel(c.id); } catch (const storage::StoreError&) {}
          std::lock_guard<std::mutex> lc(cancel_mu_);
          cancel_.insert(c.id);
        }
      try { store_->finish_job(id, storage::kCancelled, "cancelled by request", ""); } catch (const storage::StoreError&) {}
    } else {
      std::lock_guard<std::mutex> lc(cancel_mu_);
      cancel_.insert(id);
    }
  }
  if (!rec.sweep_id.empty()) store_->refresh_sweep(rec.sweep_id);
  hub_.publish(id, nullptr, "cancel requested");
  return get_job(id, false);
}

v1::Sweep JobManager::get_sweep(const std::string& id) {
  if (id.empty()) invalid("id", "required");
  const auto rec = guarded([&] { return store_->get_sweep(id); });
  if (!rec) throw ApiError{grpc::StatusCode::NOT_FOUND, "no sweep " + id};
  std::vector<storage::JobRecord> jobs;
  for (const auto& jid : rec->job_ids)
    if (auto j = store_->get_job(jid)) jobs.push_back(*j);
  return to_proto(*rec, jobs);
}

v1::ListSweepsResponse JobManager::list_sweeps(const v1::ListSweepsRequest& req) {
  if (req.page_size() < 0 || req.page_size() > 1000) invalid("page_size", "must be in [0, 1000]");
  std::vector<std::string> states;
  for (int s : req.states()) {
    if (s <= 0 || s > 5) invalid("states", "unknown state " + std::to_string(s));
    states.push_back(state_name(static_cast<v1::State>(s)));
  }
  std::string next;
  const auto sweeps = guarded([&] { return store_->list_sweeps(states, req.page_size() ? req.page_size() : 100, req.page_token(), next); });
  v1::ListSweepsResponse out;
  for (const auto& s : sweeps) *out.add_sweeps() = get_sweep(s.id);
  out.set_next_page_token(next);
  return out;
}

v1::Sweep JobManager::cancel_sweep(const std::string& id) {
  const v1::Sweep s = get_sweep(id);
  for (const auto& jid : s.job_ids()) {
    try { (void)cancel_job(jid); } catch (const ApiError& e) {
      if (e.code != grpc::StatusCode::FAILED_PRECONDITION) throw;
    }
  }
  store_->refresh_sweep(id);
  return get_sweep(id);
}

v1::QdstarCurve JobManager::curve(const v1::QueryCurveRequest& req) {
  if (req.material().empty()) invalid("material", "required (e.g. basalt)");
  if (!(req.speed() > 0) || !(req.speed() <= 1e5)) invalid("speed", "must be in (0, 1e5] m/s");
  if (!(req.angle_degrees() >= 0) || !(req.angle_degrees() < 90)) invalid("angle_degrees", "must be in [0, 90)");
  if (req.particles() < 0) invalid("particles", "must be >= 0 (0 = all resolutions)");
  const double tol = req.tolerance() > 0 ? req.tolerance() : 1e-6;
  if (!(tol < 0.5)) invalid("tolerance", "must be in (0, 0.5)");
  const auto pts = guarded([&] { return store_->query_points(req.material(), req.speed(), req.angle_degrees(), req.particles(), tol); });
  v1::QdstarCurve out;
  double rho0 = 0;
  std::vector<double> lx, ly;
  for (const auto& p : pts) {
    auto* c = out.add_points();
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
  auto fit_points = [&](bool converged_only) {
    lx.clear();
    ly.clear();
    for (const auto& p : pts)
      if (p.qdstar > 0 && p.target_radius > 0 && (!converged_only || p.status == "converged")) {
        lx.push_back(std::log(p.target_radius / 0.01));
        ly.push_back(std::log(p.qdstar));
        rho0 = p.rho0;
      }
    std::vector<double> u = lx;
    std::sort(u.begin(), u.end());
    return std::unique(u.begin(), u.end()) - u.begin();
  };
  std::string terms = "gravity";
  if (fit_points(true) < 2) {
    fit_points(false);
    terms = "gravity (including resolution-limited points)";
  }
  // Gravity term of Benz & Asphaug (1999) eq. 6, Q = B rho0 (R / 1 cm)^b: least squares in log-log
  // over the distinct radii (the strength term needs a strength model: strengthless runs have none).
  std::vector<double> ux = lx;
  std::sort(ux.begin(), ux.end());
  ux.erase(std::unique(ux.begin(), ux.end(), [](double a, double b) { return std::abs(a - b) < 1e-9; }), ux.end());
  if (ux.size() >= 2 && rho0 > 0) {
    const double n = static_cast<double>(lx.size());
    double mx = 0, my = 0;
    for (std::size_t i = 0; i < lx.size(); ++i) { mx += lx[i] / n; my += ly[i] / n; }
    double sxx = 0, sxy = 0;
    for (std::size_t i = 0; i < lx.size(); ++i) { sxx += (lx[i] - mx) * (lx[i] - mx); sxy += (lx[i] - mx) * (ly[i] - my); }
    const double b = sxy / sxx, a0 = my - b * mx;
    double ssr = 0;
    for (std::size_t i = 0; i < lx.size(); ++i) ssr += std::pow(ly[i] - (a0 + b * lx[i]), 2);
    auto* f = out.mutable_fit();
    f->set_terms(terms);
    f->set_b(b);
    f->set_rho0(rho0);
    f->set_b_coefficient(std::exp(a0) / rho0);
    f->set_rms_log_residual(std::sqrt(ssr / n));
    f->set_b_uncertainty(lx.size() > 2 ? std::sqrt(ssr / (n - 2) / sxx) : std::numeric_limits<double>::quiet_NaN());
  }
  // Reference laws, sampled for the client's plot: BA99 basalt (rho 2700 kg/m^3) and LS12 for the
  // query's material (its reference density), speed and angle, an impactor of the same density.
  eos::Material mat;
  const double rho = eos::named_material(req.material(), mat) ? mat.till.rho0 : rho0;
  double r_top = 1e6;
  for (const auto& p : pts) r_top = std::max(r_top, p.target_radius);
  const int samples = static_cast<int>(std::ceil(20 * std::log10(r_top / 1e-2)));
  const auto law = [&](const std::string& label, const std::string& style, const auto& q_of_radius) {
    auto* r = out.add_references();
    r->set_label(label);
    r->set_style(style);
    for (int i = 0; i <= samples; ++i) {
      const double radius = 1e-2 * std::pow(r_top / 1e-2, static_cast<double>(i) / samples);
      double q = std::numeric_limits<double>::quiet_NaN();
      try { q = q_of_radius(radius); } catch (const InvalidInput&) {}  // LS12: no impactor up to M_t halves it
      r->add_target_radius(radius);
      r->add_qdstar(q);
    }
  };
  law("BA99 basalt, 3 km/s", "ba99", [](double r) { return analysis::ba99_qdstar(r, 2700, analysis::kBa99Basalt3kms); });
  law("BA99 basalt, 5 km/s", "ba99", [](double r) { return analysis::ba99_qdstar(r, 2700, analysis::kBa99Basalt5kms); });
  if (rho > 0) {
    const double angle = req.angle_degrees() * std::numbers::pi / 180;
    char label[160];
    for (const auto& [p, what] : {std::pair{analysis::kLs12Strengthless, "strengthless"},
                                  std::pair{analysis::kLs12SmallBodies, "small bodies"}}) {
      std::snprintf(label, sizeof label, "LS12 c*=%.2g (%s), %.4g m/s, %.3g\u00b0", p.c_star, what, req.speed(),
                    req.angle_degrees());
      law(label, "ls12", [&, p = p](double r) {
        return analysis::ls12_qdstar_target(r, rho, req.speed(), angle, p.c_star, p.mubar);
      });
    }
  }
  return out;
}

std::filesystem::path JobManager::snapshot_path(const std::string& job_id, const std::string& name) {
  const v1::Job j = get_job(job_id, false);
  if (j.snapshots_size() == 0) throw ApiError{grpc::StatusCode::NOT_FOUND, "job " + job_id + " has no snapshots yet"};
  const std::string want = name.empty() ? j.snapshots(j.snapshots_size() - 1) : name;
  for (const auto& s : j.snapshots())
    if (s == want) return job_dir(job_id) / s;
  throw ApiError{grpc::StatusCode::NOT_FOUND, "job " + job_id + " has no snapshot \"" + want.substr(0, 200) + "\""};
}

// ---- running a job --------------------------------------------------------------------------------

void JobManager::run_job(const storage::JobRecord& job) {
  const auto dir = job_dir(job.id);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  auto stop = [this, id = job.id] {
    if (draining_) return true;
    std::lock_guard<std::mutex> lk(cancel_mu_);
    return cancel_.count(id) > 0;
  };
  auto cancelled = [this, id = job.id] {
    std::lock_guard<std::mutex> lk(cancel_mu_);
    return cancel_.count(id) > 0;
  };
  std::string error;
  sim::Result result;
  bool ran = false;
  std::optional<sim::Checkpoint> resume;
  if (!job.checkpoint.empty()) {
    try {
      resume = storage::read_checkpoint_hdf5(cfg_.data / job.checkpoint);
    } catch (const std::exception& e) {
      store_->add_event(job.id, "message", std::string("checkpoint unreadable, starting from t = 0: ") + e.what());
    }
  }
  // Snapshots already written by earlier attempts stay; new ones continue the numbering.
  std::size_t first_snapshot = 0;
  if (resume)
    if (const auto it = resume->scalars.find("server.snapshots"); it != resume->scalars.end())
      first_snapshot = static_cast<std::size_t>(it->second);
  if (job.cancel_requested) {  // cancelled while running, then drained or crashed
    store_->finish_job(job.id, storage::kCancelled, "cancelled by request", "");
    hub_.publish(job.id, nullptr, "cancelled");
    if (!job.parent_id.empty()) advance_search(job.parent_id);
    return;
  }
  if (job.attempts > 5) {
    store_->finish_job(job.id, storage::kFailed, "gave up after 5 attempts (the server stopped during each)", "");
    hub_.publish(job.id, nullptr, "failed: too many attempts");
    if (!job.parent_id.empty()) advance_search(job.parent_id);
    return;
  }
  hub_.publish(job.id, nullptr, resume ? "resumed from checkpoint" : "started");
  std::optional<JobObserver> obs;
  try {
    const v1::Scene msg = parse_scene_json(job.scene_json);
    scene::Scene sc = to_engine(msg);
    const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    sc.solver.threads = cfg_.threads_per_job > 0 ? cfg_.threads_per_job : std::max(1, hw / cfg_.workers);
    int trials_done = 0;
    if (!job.parent_id.empty()) {
      storage::JobFilter f;
      f.parent_id = job.parent_id;
      std::string next;
      for (const auto& c : store_->list_jobs(f, storage::Store::kMaxPageSize, "", next))
        trials_done += storage::is_final_state(c.state) ? 1 : 0;
    }
    obs.emplace(*this, job, dir, stop, first_snapshot, trials_done);
    // A checkpoint the engine cannot use (another driver, or the layout of an older version after an
    // upgrade) costs the job its progress, not its result: it starts again from t = 0.
    if (resume)
      if (const std::string why = sim::resume_refusal(sc, *resume); !why.empty()) {
        store_->add_event(job.id, "message", "checkpoint not usable (" + why + "), starting from t = 0");
        resume.reset();
      }
    result = sim::run(sc, *obs, *bodies_, resume ? &*resume : nullptr);
    ran = true;
  } catch (const InvalidInput& e) {
    error = std::string("invalid scene: ") + e.what();
  } catch (const std::exception& e) {
    error = std::string("internal error: ") + e.what();
  }
  if (auto* dc = dynamic_cast<storage::DiskBodyCache*>(bodies_.get())) {
    const std::string e = dc->last_error();
    std::lock_guard<std::mutex> lk(cancel_mu_);
    if (!e.empty() && e != body_error_) {
      body_error_ = e;
      try { store_->add_event(job.id, "message", "body cache: " + e); } catch (...) {}
    }
  }
  try {
    if (draining_ && !cancelled() && !(ran && result.ok)) {
      store_->requeue(job.id, "server draining: checkpointed and requeued");
      hub_.publish(job.id, nullptr, "requeued (server draining)");
      return;
    }
    std::string state = storage::kCompleted;
    if (cancelled()) { state = storage::kCancelled; error = "cancelled by request"; }
    else if (obs && obs->error()) { state = storage::kFailed; error = *obs->error(); }
    else if (!ran) state = storage::kFailed;
    else if (!result.ok) { state = storage::kFailed; error = result.error.empty() ? "run failed (no reason given)" : result.error; }
    std::string summary;
    if (ran) {
      nlohmann::json scene_json = nlohmann::json::parse(job.scene_json, nullptr, false);
      auto s = storage::make_summary(result, obs ? obs->last_snapshot() : "", scene_json, QDSTAR_VERSION);
      s["job_id"] = job.id;
      summary = s.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
      storage::write_summary(dir / "summary.json", s);
    }
    if (obs) {
      v1::Progress last = obs->progress();
      if (state == storage::kCompleted) { last.set_fraction(1); last.set_eta_seconds(0); }
      store_->set_progress(job.id, progress_to_json(last));
    }
    store_->finish_job(job.id, state, error, summary);
  } catch (const storage::StoreError& e) {
    std::fprintf(stderr, "qdstard: finishing %s: %s\n", job.id.c_str(), e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qdstard: finishing %s: %s\n", job.id.c_str(), e.what());
    try { store_->finish_job(job.id, storage::kFailed, std::string("writing the result: ") + e.what(), ""); } catch (...) {}
  }
  { std::lock_guard<std::mutex> lk(cancel_mu_); cancel_.erase(job.id); }
  hub_.publish(job.id, obs ? &obs->progress() : nullptr, "finished");
  if (!job.parent_id.empty()) advance_search(job.parent_id);
  if (!job.sweep_id.empty()) store_->refresh_sweep(job.sweep_id);
}

void JobManager::advance_search(const std::string& id) {
  std::lock_guard<std::mutex> lk(search_mu_);
  try {
    const auto job = store_->get_job(id);
    if (!job || storage::is_final_state(job->state)) return;
    const v1::Scene msg = parse_scene_json(job->scene_json);
    const scene::Scene sc = to_engine(msg);
    const sim::SearchPlan plan = sim::search_plan(sc);
    storage::JobFilter f;
    f.parent_id = id;
    std::string next;
    const auto children = store_->list_jobs(f, 1000, "", next);
    std::vector<analysis::Trial> trials;
    sim::Result r;
    r.physics.push_back(plan.first_line);
    for (const auto& c : children) {
      if (!storage::is_final_state(c.state)) return;  // a trial is still queued or running
      if (c.state == storage::kCancelled) return;      // the search is being cancelled
      const auto s = nlohmann::json::parse(c.summary_json.empty() ? "{}" : c.summary_json, nullptr, false);
      const bool ok = c.state == storage::kCompleted;
      trials.push_back(sim::trial_of(s.is_object() ? s.get<sim::Result>() : sim::Result{}, ok));
      r.as<results::SearchResult>().runs.push_back(run_entry(s.is_object() ? s : nlohmann::json::object(), ok));
      if (s.is_object()) {
        if (s.contains("steps") && s["steps"].is_number()) r.steps += s["steps"].get<std::int64_t>();
        if (s.contains("particles") && s["particles"].is_number()) r.particles = std::max(r.particles, s["particles"].get<std::int64_t>());
        if (s.contains("energy_relative_error") && s["energy_relative_error"].is_number())
          r.energy_relative_error = std::max(r.energy_relative_error, s["energy_relative_error"].get<double>());
        if (s.contains("wall_seconds") && s["wall_seconds"].is_number()) r.wall_seconds += s["wall_seconds"].get<double>();
      }
      if (!ok) r.physics.push_back("run " + std::to_string(trials.size()) + " failed: " + c.error);
    }
    if (job->state == storage::kQueued) {
      store_->mark_running(id);
      if (!job->sweep_id.empty()) store_->refresh_sweep(job->sweep_id);
    }
    const analysis::Decision d = analysis::next_step(plan.spec, trials);
    v1::Progress pg;
    pg.set_phase("search");
    pg.set_trials_done(static_cast<int>(trials.size()));
    pg.set_fraction(std::min(0.95, static_cast<double>(trials.size()) / std::max(1, plan.spec.max_runs / 2)));
    pg.set_eta_seconds(-1);
    pg.set_wall_seconds(r.wall_seconds);
    if (const auto* sr = r.get<results::SearchResult>(); sr && !sr->runs.empty())
      pg.set_largest_remnant_mass_fraction(sr->runs.back().largest_remnant_mass_fraction);
    if (d.kind == analysis::Decision::Kind::kRun) {
      const scene::Scene trial = sim::search_trial(sc, d.next_q);
      // The trial as a proto scene: the search's scene with `collision` in place of `qdstar`.
      v1::Scene tm = msg;
      auto* col = tm.mutable_collision();
      const auto& c = std::get<scene::Collision>(trial.problem);
      *col->mutable_target() = msg.qdstar().target();
      col->mutable_impactor()->set_material(c.impactor.material);
      col->set_mass_ratio(c.mass_ratio);
      col->set_speed(c.speed);
      col->set_angle_degrees(c.angle_degrees);
      storage::JobRecord rec = new_record(tm, "", job->priority, {});
      rec.labels = job->labels;
      rec.parent_id = id;
      rec.sweep_id = job->sweep_id;
      (void)store_->submit_job(rec, 0, false);
      store_->set_progress(id, progress_to_json(pg));
      hub_.publish(id, &pg, "trial " + std::to_string(trials.size() + 1) + " queued at Q = " + std::to_string(d.next_q) + " J/kg");
      notify_workers();
      return;
    }
    sim::search_fields(plan, d, trials.size(), r);
    nlohmann::json scene_json = nlohmann::json::parse(job->scene_json, nullptr, false);
    auto s = storage::make_summary(r, "", scene_json, QDSTAR_VERSION);
    s["job_id"] = id;
    std::optional<storage::QdstarPoint> point;
    if (r.ok) {
      const auto& q = msg.qdstar();
      storage::QdstarPoint p;
      p.job_id = id;
      p.material = q.target().material().empty() ? "basalt" : q.target().material();
      p.impactor_material = q.impactor_material().empty() ? p.material : q.impactor_material();
      p.target_radius = q.target().radius();
      p.speed = q.speed();
      p.angle_degrees = q.angle_degrees();
      p.particles = q.target().particles();
      p.qdstar = d.estimate.qdstar;
      p.qdstar_uncertainty = d.estimate.qdstar_uncertainty;
      p.q_rd_star = d.estimate.q_rd_star;
      p.q_rd_star_uncertainty = d.estimate.q_rd_star_uncertainty;
      p.rho0 = plan.rho0;
      p.status = d.reason.find("resolution-limited") != std::string::npos ? "resolution-limited" : "converged";
      p.runs = static_cast<int>(trials.size());
      point = p;
    }
    std::error_code ec;
    std::filesystem::create_directories(job_dir(id), ec);
    storage::write_summary(job_dir(id) / "summary.json", s);
    pg.set_fraction(1);
    pg.set_eta_seconds(0);
    store_->set_progress(id, progress_to_json(pg));
    store_->finish_job(id, r.ok ? storage::kCompleted : storage::kFailed, r.error,
                       s.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), point);
    pg.set_fraction(1);
    hub_.publish(id, &pg, r.ok ? "Q_D* = " + std::to_string(d.estimate.qdstar) + " J/kg" : r.error);
    if (!job->sweep_id.empty()) store_->refresh_sweep(job->sweep_id);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qdstard: search %s: %s\n", id.c_str(), e.what());
    try { store_->finish_job(id, storage::kFailed, std::string("search scheduling failed: ") + e.what(), ""); } catch (...) {}
    hub_.publish(id, nullptr, e.what());
  }
}

}  // namespace qdstar::server
