// qdstar server: scheduling. The worker pool claims queued jobs and runs them (run_job); a Q_D*
// search is a state machine over its trials (advance_search): after each trial ends, the engine's
// next_step picks the next trial or the search finishes with its estimate.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <thread>

#include <pthread.h>

#include <nlohmann/json.hpp>

#include "attempt.hpp"
#include "convert.hpp"
#include "core/error.hpp"
#include "jobs.hpp"
#include "observer.hpp"
#include "records.hpp"
#include "results/results_json.hpp"
#include "sim/run.hpp"
#include "storage/checkpoint_io.hpp"
#include "storage/disk_body_cache.hpp"
#include "storage/summary.hpp"
#include "files/disk.hpp"
#include "validation.hpp"

#ifndef QDSTAR_VERSION
#define QDSTAR_VERSION "unknown"
#endif

namespace qdstar::server {
namespace {

using Clock = std::chrono::steady_clock;

/// Attempts in a row without a checkpoint (the server stopped during each) before a job is failed.
/// Attempts that checkpointed do not count: a long job survives any number of restarts.
constexpr int kMaxStalledAttempts = 5;

/// A search's summary "runs" entry from a trial's stored summary (NaN where the trial wrote none).
results::TrialRecord run_entry(const nlohmann::json& s, bool ok) {
  auto get = [&](const char* k) { return s.contains(k) && s[k].is_number() ? s[k].get<double>() : std::numeric_limits<double>::quiet_NaN(); };
  return {get("specific_impact_energy"), get("reduced_specific_impact_energy"), get("largest_remnant_mass_fraction"),
          get("largest_remnant_mass_fraction_total"), get("second_remnant_mass_fraction"), get("impactor_particles"),
          ok, get("wall_seconds"), get("energy_relative_error")};
}

}  // namespace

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
  if (cfg_.executor == "slurm") {
    // Batch jobs a previous process handed to Slurm run on without it: follow them again.
    storage::JobFilter r;
    r.states = {storage::kRunning};
    std::string page, more;
    for (;;) {
      for (const auto& j : store_->list_jobs(r, 1000, page, more))
        if (j.executor == "slurm" && !j.slurm_job_id.empty() && j.runs_on_worker) slurm_track(j);
      if (more.empty()) break;
      page = more;
    }
    if (const auto n = slurm_in_flight(); n > 0) std::fprintf(stderr, "qdstard: following %zu Slurm batch job(s) again\n", n);
    slurm_thread_ = std::thread([this] { slurm_loop(); });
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
  if (slurm_thread_.joinable()) slurm_thread_.join();
}

void JobManager::worker_loop(int index) {
  // Named for `top -H` and the service bench, which tells the engine's CPU (this thread and the
  // OpenMP threads it starts, which inherit the name) from the service's. 15 characters at most.
  const std::string name = "qds-worker-" + std::to_string(index % 1000);
  pthread_setname_np(pthread_self(), name.c_str());
  while (!stopping_) {
    retry_parked_searches();
    const bool slurm = cfg_.executor == "slurm";
    if (slurm && slurm_in_flight() >= static_cast<std::size_t>(cfg_.slurm.max_jobs)) {
      std::unique_lock<std::mutex> lk(work_mu_);
      work_cv_.wait_for(lk, std::chrono::milliseconds(500));
      continue;
    }
    std::optional<storage::JobRecord> job;
    try {
      job = store_->claim_next(cfg_.max_running_per_user);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "qdstard: claiming a job: %s\n", e.what());
    }
    if (!job) {
      std::unique_lock<std::mutex> lk(work_mu_);
      work_cv_.wait_for(lk, std::chrono::milliseconds(500));
      continue;
    }
    if (slurm) {
      try {
        dispatch_slurm(*job);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "qdstard: handing %s to Slurm: %s\n", job->id.c_str(), e.what());
        (void)until_stored(job->id, [&] { store_->requeue(job->id, capped(std::string("handing it to Slurm failed: ") + e.what())); });
      }
      continue;
    }
    ++running_;
    try {
      run_job(*job);
    } catch (const std::exception& e) {
      // A store write before the run (an event) failed, a full disk for instance: the job fails with
      // the reason once the store takes it; the worker goes on.
      std::fprintf(stderr, "qdstard: running %s: %s\n", job->id.c_str(), e.what());
      (void)until_stored(job->id, [&] { store_->finish_job(job->id, storage::kFailed, capped(std::string("internal error: ") + e.what()), ""); });
      hub_.publish(job->id, nullptr, "failed");
      hub_.retire(job->id);
    }
    --running_;
  }
}

// ---- running a job --------------------------------------------------------------------------------

bool JobManager::ended_before_start(const storage::JobRecord& job) {
  if (job.cancel_requested) {  // cancelled while running, then drained or crashed
    store_->finish_job(job.id, storage::kCancelled, "cancelled by request", "");
    hub_.publish(job.id, nullptr, "cancelled");
  } else if (job.stalled_attempts > kMaxStalledAttempts) {
    store_->finish_job(job.id, storage::kFailed,
                       "gave up after " + std::to_string(kMaxStalledAttempts) +
                           " attempts in a row that each ended (the server stopped) before a checkpoint", "");
    hub_.publish(job.id, nullptr, "failed: too many attempts without progress");
  } else {
    return false;
  }
  hub_.retire(job.id);
  if (!job.parent_id.empty()) advance_search(job.parent_id);
  return true;
}

StoreSink JobManager::sink_for(const storage::JobRecord& job) {
  int trials_done = 0;
  if (!job.parent_id.empty()) {
    storage::JobFilter f;
    f.parent_id = job.parent_id;
    std::string next;
    for (const auto& c : store_->list_jobs(f, storage::Store::kMaxPageSize, "", next))
      trials_done += storage::is_final_state(c.state) ? 1 : 0;
  }
  return StoreSink(*store_, hub_, job.id, job.parent_id, trials_done);
}

int JobManager::threads_per_job() const {
  const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return cfg_.threads_per_job > 0 ? cfg_.threads_per_job : std::max(1, hw / cfg_.workers);
}

void JobManager::run_job(const storage::JobRecord& job) {
  auto stop = [this, id = job.id] {
    if (draining_) return true;
    std::lock_guard<std::mutex> lk(cancel_mu_);
    return cancel_.count(id) > 0;
  };
  if (ended_before_start(job)) return;
  hub_.publish(job.id, nullptr, job.checkpoint.empty() ? "started" : "resumed from checkpoint");
  StoreSink sink = sink_for(job);
  const AttemptInput in{job.id, job.scene_json, job.checkpoint, cfg_.data, threads_per_job(), cfg_.checkpoint_seconds};
  const AttemptOutcome out = run_attempt(in, sink, *bodies_, stop);
  if (auto* dc = dynamic_cast<storage::DiskBodyCache*>(bodies_.get())) {
    const std::string e = dc->last_error();
    std::lock_guard<std::mutex> lk(cancel_mu_);
    if (!e.empty() && e != body_error_) {
      body_error_ = e;
      try { store_->add_event(job.id, "message", "body cache: " + e); } catch (...) {}
    }
  }
  const bool cancelled = [&] {
    std::lock_guard<std::mutex> lk(cancel_mu_);
    return cancel_.count(job.id) > 0;
  }();
  if (draining_ && !cancelled && out.state != storage::kCompleted) {
    if (until_stored(job.id, [&] { store_->requeue(job.id, "server draining: checkpointed and requeued"); }))
      hub_.publish(job.id, nullptr, "requeued (server draining)");
    return;
  }
  finish_attempt(job, out, cancelled);
}

void JobManager::finish_attempt(const storage::JobRecord& job, const AttemptOutcome& out, bool cancelled) {
  std::string state = out.state, error = out.error;
  if (cancelled) { state = storage::kCancelled; error = "cancelled by request"; }
  v1::Progress last = out.progress;
  if (state == storage::kCompleted) { last.set_fraction(1); last.set_eta_seconds(0); }
  (void)until_stored(job.id, [&] {
    if (out.observed) store_->set_progress(job.id, progress_to_json(last));
    store_->finish_job(job.id, state, error, out.summary);
  });
  metrics_.job_finished(job.kind, !job.parent_id.empty(), state, out.wall_seconds, out.particle_updates);
  { std::lock_guard<std::mutex> lk(cancel_mu_); cancel_.erase(job.id); }
  hub_.publish(job.id, out.observed ? &out.progress : nullptr, "finished");
  hub_.retire(job.id);
  if (!job.parent_id.empty()) advance_search(job.parent_id);
  if (!job.sweep_id.empty()) store_->refresh_sweep(job.sweep_id);
}

bool JobManager::until_stored(const std::string& id, const std::function<void()>& write) {
  Clock::time_point logged{};
  for (;;) {
    try {
      write();
      return true;
    } catch (const storage::StoreError& e) {
      if (e.code != storage::StoreError::Code::kResourceExhausted && e.code != storage::StoreError::Code::kInternal) {
        std::fprintf(stderr, "qdstard: finishing %s: %s\n", id.c_str(), e.what());
        return false;  // refused for good (the job is already final, or gone)
      }
      std::string why = files::no_space(cfg_.data);
      if (why.empty()) why = e.what();
      if (Clock::now() - logged > std::chrono::minutes(1)) {
        std::fprintf(stderr, "qdstard: %s: the store cannot record the end of this job (%s); it waits, RUNNING, and is "
                             "retried every 5 s\n", id.c_str(), why.c_str());
        hub_.publish(id, nullptr, "waiting to be stored: " + why);
        logged = Clock::now();
      }
    }
    std::unique_lock<std::mutex> lk(work_mu_);
    if (work_cv_.wait_for(lk, std::chrono::seconds(5), [&] { return stopping_.load(); })) return false;
  }
}

/// The stored Q_D* of the search's target (material, impactor material, radius, speed and angle equal
/// to 1e-6) at the resolution nearest its own in ln N (the lower on a tie), other than its own count,
/// among the searches of its owner (another user's results neither shape nor show in this one).
std::optional<storage::QdstarPoint> JobManager::stored_guess(const scene::QdstarSearch& s, const storage::JobRecord& search) {
  const std::string& id = search.id;
  const std::string impactor = s.impactor_material.empty() ? s.target.material : s.impactor_material;
  std::optional<storage::QdstarPoint> best;
  double best_d = 0;
  for (const auto& p : store_->query_points(s.target.material, s.speed, s.angle_degrees, 0, 1e-6, search.owner)) {
    if (p.job_id == id || p.impactor_material != impactor || !(p.qdstar > 0) || p.particles == s.target.particles ||
        p.particles <= 0 || std::abs(p.target_radius - s.target.radius) > 1e-6 * s.target.radius)
      continue;
    const double d = std::abs(std::log(static_cast<double>(p.particles) / static_cast<double>(s.target.particles)));
    if (!best || d < best_d || (d == best_d && p.particles < best->particles)) {
      best = p;
      best_d = d;
    }
  }
  return best;
}

void JobManager::retry_parked_searches() {
  std::vector<std::string> ids;
  {
    std::lock_guard<std::mutex> lk(search_mu_);
    const auto now = std::chrono::steady_clock::now();
    if (parked_.empty() || now < parked_retry_) return;
    parked_retry_ = now + std::chrono::seconds(5);
    for (const auto& [id, logged] : parked_) ids.push_back(id);
  }
  for (const auto& id : ids) advance_search(id);
}

void JobManager::park_search(const std::string& id, const std::string& why) {
  const auto now = std::chrono::steady_clock::now();
  auto [it, fresh] = parked_.try_emplace(id, now);
  if (!fresh && now - it->second < std::chrono::minutes(1)) return;
  it->second = now;
  std::fprintf(stderr, "qdstard: search %s waits for disk space (%s); it is tried again every 5 s\n", id.c_str(), why.c_str());
  try {
    store_->add_event(id, "message", "waiting for disk space: " + why);
  } catch (const std::exception&) {
    it->second = now - std::chrono::minutes(2);  // the store is full too: again at the next retry
  }
  hub_.publish(id, nullptr, "waiting for disk space: " + why);
}

namespace {

/// A trial that failed for want of disk space (the observer's and the store's reasons say so): not
/// a result of the physics. A search runs it again once there is space, up to kDiskRetries times.
bool failed_for_disk(const storage::JobRecord& trial) {
  return trial.state == storage::kFailed && (trial.error.find("no space left on device") != std::string::npos ||
                                             trial.error.find("no space left on the disk") != std::string::npos);
}
constexpr int kDiskRetries = 3;

}  // namespace

void JobManager::advance_search(const std::string& id) {
  std::lock_guard<std::mutex> lk(search_mu_);
  // Room to go on: --min-free-mb, and at least no_space's default margin (16 MiB: a trial's
  // snapshots and checkpoint, which the observer refuses to start without).
  const auto min_free = std::max(static_cast<std::int64_t>(cfg_.min_free_mb * 1048576.0), std::int64_t{16} << 20);
  try {
    const auto job = store_->get_job(id);
    if (!job || storage::is_final_state(job->state)) return;
    v1::Scene msg;
    scene::Scene sc = stored_scene(job->scene_json, &msg);
    auto& search = std::get<scene::QdstarSearch>(sc.problem);
    storage::JobFilter f;
    f.parent_id = id;
    std::string next;
    const auto children = store_->list_jobs(f, 1000, "", next);
    std::vector<analysis::Trial> trials;
    sim::Result r;
    int disk_failures = 0;
    for (const auto& c : children)
      if (failed_for_disk(c)) ++disk_failures;
    for (const auto& c : children) {
      if (!storage::is_final_state(c.state)) return;  // a trial is still queued or running
      if (c.state == storage::kCancelled) return;      // the search is being cancelled
      if (disk_failures <= kDiskRetries && failed_for_disk(c)) continue;  // run again (below), not a result
      // The trial's stored summary, read back into the engine's result by the one mapping.
      const auto s = nlohmann::json::parse(c.summary_json.empty() ? "{}" : c.summary_json, nullptr, false);
      const bool ok = c.state == storage::kCompleted;
      const sim::Result trial = s.is_object() ? s.get<sim::Result>() : sim::Result{};
      trials.push_back(sim::trial_of(trial, ok));
      r.as<results::SearchResult>().runs.push_back(run_entry(s.is_object() ? s : nlohmann::json::object(), ok));
      r.steps += trial.steps;
      r.particles = std::max(r.particles, trial.particles);
      if (std::isfinite(trial.energy_relative_error)) r.energy_relative_error = std::max(r.energy_relative_error, trial.energy_relative_error);
      if (std::isfinite(trial.wall_seconds)) r.wall_seconds += trial.wall_seconds;
      if (!ok) r.physics.push_back("run " + std::to_string(trials.size()) + " failed: " + c.error);
    }
    // The first trial: the scene's q_first, else the stored Q_D* of the same target at the nearest other
    // resolution, else LS12 (sim::search_plan). Once a trial ran, its Q stands for the guess (it only
    // matters again if every run failed), so the choice does not change under a search that is running.
    std::string first_event;
    if (!(search.q_first > 0)) {
      if (!trials.empty() && trials.front().q > 0) {
        search.q_first = trials.front().q;
        search.q_first_source = "the first trial's Q, chosen when the search started (its first event says why)";
      } else if (const auto g = stored_guess(search, *job)) {
        search.q_first = g->qdstar;
        search.q_first_source = "the stored Q_D* of the same target at " + std::to_string(g->particles) +
                                " particles, job " + g->job_id;
        first_event = "first trial near " + search.q_first_source;
      }
    }
    const sim::SearchPlan plan = sim::search_plan(sc);
    r.physics.insert(r.physics.begin(), plan.first_line);
    if (children.empty()) store_->add_event(id, "message", first_event.empty() ? plan.first_line : first_event);
    if (job->state == storage::kQueued) {
      store_->mark_running(id);
      if (!job->sweep_id.empty()) store_->refresh_sweep(job->sweep_id);
    }
    // The last trial failed for the disk: wait for space, then run it again (the same decision, as
    // the failed trial is left out).
    if (!children.empty() && failed_for_disk(children.back()) && disk_failures <= kDiskRetries) {
      if (std::string full = files::no_space(cfg_.data, min_free); !full.empty()) return park_search(id, full);
    }
    parked_.erase(id);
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
      // The engine's trial scene, stored as the search's scene (its name, solver and physics as the
      // user wrote them) with the trial's collision in place of `qdstar`.
      const scene::Scene trial = sim::search_trial(sc, d.next_q);
      v1::Scene tm = msg;
      *tm.mutable_collision() = to_proto(std::get<scene::Collision>(trial.problem));
      storage::JobRecord rec = new_record(tm, "", job->priority, {});
      rec.labels = job->labels;
      rec.parent_id = id;
      rec.sweep_id = job->sweep_id;
      rec.owner = job->owner;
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
      storage::QdstarPoint p;
      p.job_id = id;
      p.material = search.target.material;
      p.impactor_material = search.impactor_material.empty() ? p.material : search.impactor_material;
      p.target_radius = search.target.radius;
      p.speed = search.speed;
      p.angle_degrees = search.angle_degrees;
      p.particles = search.target.particles;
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
    hub_.retire(id);
    if (!job->sweep_id.empty()) store_->refresh_sweep(job->sweep_id);
  } catch (const std::exception& e) {
    // A full disk (a store write or the summary failed for it): parked, retried once there is room.
    const auto* store_error = dynamic_cast<const storage::StoreError*>(&e);
    std::string full = files::no_space(cfg_.data, min_free);
    if (full.empty() && store_error && store_error->code == storage::StoreError::Code::kResourceExhausted) full = e.what();
    if (!full.empty()) return park_search(id, full);
    parked_.erase(id);
    std::fprintf(stderr, "qdstard: search %s: %s\n", id.c_str(), e.what());
    try { store_->finish_job(id, storage::kFailed, std::string("search scheduling failed: ") + e.what(), ""); } catch (...) {}
    hub_.publish(id, nullptr, e.what());
    hub_.retire(id);
  }
}

}  // namespace qdstar::server
