// qdstar server: the job manager (see jobs.hpp): set-up, submitting, reading and cancelling jobs.
// Elsewhere: validation.cpp (checks), sweeps.cpp, curve.cpp (QueryCurve), scheduler.cpp (workers,
// run_job, the search state machine), observer.cpp (a running job's observer), hub.cpp.
#include "jobs.hpp"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cstdio>
#include <random>

#include <nlohmann/json.hpp>

#include "convert.hpp"
#include "files/atomic_file.hpp"
#include "files/disk.hpp"
#include "records.hpp"
#include "storage/disk_body_cache.hpp"
#include "storage/sha256.hpp"
#include "validation.hpp"

namespace qdstar::server {

namespace pb = google::protobuf;

/// A new random id with `prefix` ("job-", "sweep-").
std::string new_id(const char* prefix) {
  using Clock = std::chrono::steady_clock;
  thread_local std::mt19937_64 rng{std::random_device{}() ^ static_cast<std::uint64_t>(Clock::now().time_since_epoch().count())};
  char buf[32];
  std::snprintf(buf, sizeof buf, "%s%016llx", prefix, static_cast<unsigned long long>(rng()));
  return buf;
}

void check_store_beside_jobs(const std::filesystem::path& data) {
  const auto db = data / "qdstar.sqlite";
  std::error_code ec;
  if (std::filesystem::exists(db, ec) && std::filesystem::file_size(db, ec) > 0) return;
  // A new store beside the folders of jobs it does not know would orphan them (and reuse nothing).
  std::size_t folders = 0;
  for (const auto& e : std::filesystem::directory_iterator(data / "jobs", ec)) folders += e.is_directory(ec) ? 1 : 0;
  if (folders > 0)
    throw std::runtime_error("the job store " + db.string() + " is missing or empty, but " + (data / "jobs").string() +
                             " holds " + std::to_string(folders) +
                             " job folder(s): restore the store from a backup (docs/operations.md, \"Backup\"), or move "
                             "the job folders away to start with an empty store");
}

JobManager::JobManager(ServeConfig config) : cfg_(std::move(config)) {
  if (cfg_.workers < 1 || cfg_.workers > 256) throw std::runtime_error("workers must be in [1, 256]");
  if (cfg_.executor != "local" && cfg_.executor != "slurm")
    throw std::runtime_error("--executor " + cfg_.executor.substr(0, 64) + ": expected local or slurm");
  std::filesystem::create_directories(cfg_.data / "jobs");
  const auto db = cfg_.data / "qdstar.sqlite";
  check_store_beside_jobs(cfg_.data);
  // Temporary files of writes that a kill -9 interrupted (their writer's process is gone). Nothing of
  // this process writes there before this point, so files carrying its own PID are stale as well.
  // With Slurm the writers of job folders and bodies may be batch jobs on other nodes, whose PIDs
  // mean nothing here: a job folder is swept when its next batch job is submitted instead.
  if (cfg_.executor == "local")
    if (const auto removed = files::remove_orphan_temporaries(cfg_.data, true); removed > 0)
      std::fprintf(stderr, "qdstard: removed %zu temporary file(s) left by an interrupted write\n", removed);
  store_ = std::make_unique<storage::Store>(db);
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
  if (slurm_thread_.joinable()) slurm_thread_.join();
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

v1::SubmitJobResponse JobManager::submit_job(const Caller& who, const v1::SubmitJobRequest& req) {
  if (draining_) throw ApiError{grpc::StatusCode::UNAVAILABLE, "the server is draining; submit again later"};
  if (!req.has_scene()) invalid("scene", "required");
  check_key_priority_labels(req.idempotency_key(), req.priority(), req.labels());
  check_scene(req.scene(), "scene");
  check_disk();
  storage::JobRecord rec = new_record(req.scene(), req.idempotency_key(), req.priority(), req.labels());
  rec.owner = who.user;  // deduplicated among this owner's jobs only
  const auto res = guarded([&] { return store_->submit_job(rec, storage::SubmitLimits{cfg_.max_queued, cfg_.max_jobs_per_user}); });
  v1::SubmitJobResponse out;
  out.set_existing(res.existing);
  if (!res.existing) {
    if (res.job.kind == "qdstar") advance_search(res.job.id);
    else notify_workers();
    hub_.publish(res.job.id, nullptr);
  }
  *out.mutable_job() = get_job(who, res.job.id, false);
  return out;
}

void JobManager::check_disk() const {
  const auto margin = static_cast<std::int64_t>(cfg_.min_free_mb * 1048576.0);
  if (std::string full = files::no_space(cfg_.data, margin); !full.empty()) {
    char mb[32];
    std::snprintf(mb, sizeof mb, "%g", cfg_.min_free_mb);
    throw ApiError{grpc::StatusCode::RESOURCE_EXHAUSTED, full + ": the server takes no new jobs until its data directory has " +
                                                             mb + " MiB free (qdstard serve --min-free-mb)"};
  }
}

v1::Job JobManager::get_job(const Caller& who, const std::string& id, bool events) {
  check_id(id);
  const auto rec = guarded([&] { return store_->get_job(id); });
  if (!rec || !who.may_see(rec->owner)) throw ApiError{grpc::StatusCode::NOT_FOUND, "no job " + id};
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

v1::ListJobsResponse JobManager::list_jobs(const Caller& who, const v1::ListJobsRequest& req) {
  if (req.page_size() < 0 || req.page_size() > 1000) invalid("page_size", "must be in [0, 1000]");
  storage::JobFilter f;
  for (int s : req.states()) {
    if (s <= 0 || s > 5) invalid("states", "unknown state " + std::to_string(s));
    f.states.push_back(state_name(static_cast<v1::State>(s)));
  }
  f.kind = req.kind();
  f.sweep_id = req.sweep_id();
  f.parent_id = req.parent_id();
  f.owner = who.scope();
  check_key_priority_labels("", 0, req.labels());  // at most 32 label filters, each of bounded size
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

v1::Job JobManager::cancel_job(const Caller& who, const std::string& id) {
  (void)get_job(who, id, false);  // theirs, else NOT_FOUND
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
          {
            std::lock_guard<std::mutex> lc(cancel_mu_);
            cancel_.insert(c.id);
          }
          slurm_cancel(c.id);
        }
      try { store_->finish_job(id, storage::kCancelled, "cancelled by request", ""); } catch (const storage::StoreError&) {}
    } else {
      {
        std::lock_guard<std::mutex> lc(cancel_mu_);
        cancel_.insert(id);
      }
      slurm_cancel(id);
    }
  }
  if (!rec.sweep_id.empty()) store_->refresh_sweep(rec.sweep_id);
  hub_.publish(id, nullptr, "cancel requested");
  v1::Job out = get_job(who, id, false);
  // A queued job is cancelled at once; a running one retires when its worker stops it.
  if (out.state() == v1::COMPLETED || out.state() == v1::FAILED || out.state() == v1::CANCELLED) hub_.retire(id);
  return out;
}

JobManager::SnapshotFile JobManager::snapshot_file(const Caller& who, const std::string& job_id, const std::string& name) {
  namespace fs = std::filesystem;
  const v1::Job j = get_job(who, job_id, false);
  if (j.snapshots_size() == 0) throw ApiError{grpc::StatusCode::NOT_FOUND, "job " + job_id + " has no snapshots yet"};
  const std::string want = name.empty() ? j.snapshots(j.snapshots_size() - 1) : name;
  if (std::find(j.snapshots().begin(), j.snapshots().end(), want) == j.snapshots().end())
    throw ApiError{grpc::StatusCode::NOT_FOUND, "job " + job_id + " has no snapshot \"" + want.substr(0, 200) + "\""};
  SnapshotFile out;
  out.path = job_dir(job_id) / want;
  auto lost = [&](const std::string& why) {
    return ApiError{grpc::StatusCode::DATA_LOSS, "snapshot " + want + " of job " + job_id + " " + why + ": not served"};
  };
  std::error_code ec;
  const auto st = fs::symlink_status(out.path, ec);
  if (ec || !fs::exists(st)) throw lost("is missing from the data directory");
  if (!fs::is_regular_file(st)) throw lost("is not a regular file (a link or a folder)");
  const fs::path real = fs::canonical(out.path, ec), root = fs::canonical(cfg_.data, ec);
  const auto rel = real.lexically_relative(root);
  if (ec || rel.empty() || *rel.begin() == "..") throw lost("lies outside the data directory");
  if (const auto rec = store_->snapshot_record(job_id, fs::relative(out.path, cfg_.data, ec).string())) {
    out.size = rec->first;
    out.sha256 = rec->second;
    const auto size = static_cast<std::int64_t>(fs::file_size(out.path, ec));
    if (ec || size != out.size)
      throw lost("is damaged (" + std::to_string(size) + " bytes, " + std::to_string(out.size) + " when written)");
  }
  return out;
}

}  // namespace qdstar::server
