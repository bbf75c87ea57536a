// qdstar storage: the job store's repository, opening and jobs (sweeps, Q_D* points and the health
// check: store_sweeps.cpp): every Store method as one transaction with prepared statements
// (storage/sqlite.hpp), on a schema kept by storage/migrations.hpp. See store.hpp for the behaviour.
#include "storage/store.hpp"

#include <algorithm>
#include <utility>

#include "storage/migrations.hpp"
#include "storage/sqlite.hpp"
#include "storage/store_rows.hpp"

namespace qdstar::storage {

bool is_final_state(const std::string& state) {
  return state == kCompleted || state == kFailed || state == kCancelled;
}

namespace {

using Code = StoreError::Code;
using sqlite::Stmt;
using sqlite::Txn;
using namespace rows;

}  // namespace

// ---- open --------------------------------------------------------------------------------------

Store::Store(const std::filesystem::path& file)
    : db_(std::make_unique<sqlite::Connection>(file, "open job store " + file.string())), file_(file) {
  const std::string op = "open job store " + file.string();
  {
    // Damage found now, not at the first write that touches it (which would fail a job's update).
    Stmt s(db_->get(), "PRAGMA quick_check(5)", op + ": quick_check");
    std::string found;
    while (s.step()) {
      const std::string row = s.text(0);
      if (row == "ok") break;
      found += (found.empty() ? "" : "; ") + row.substr(0, 200);
    }
    if (!found.empty())
      throw StoreError(Code::kInternal, op + ": the file is damaged (quick_check: " + found +
                                            "); restore it from a backup (docs/operations.md, \"Backup\")");
  }
  migrations::upgrade(db_->get(), file.string());
}

Store::~Store() = default;

int Store::schema_version() { return migrations::latest_version(); }

int Store::file_schema_version() {
  std::lock_guard lk(mu_);
  return migrations::file_version(db_->get(), "file_schema_version");
}

// ---- jobs ----------------------------------------------------------------------------------------

SubmitResult Store::submit_job(JobRecord job, const SubmitLimits& limits, bool dedupe) {
  const std::int64_t max_queued = limits.max_queued;
  std::lock_guard lk(mu_);
  const std::string op = "submit_job(" + job.id + ")";
  Txn t(db_->get(), true, op);
  if (!job.idempotency_key.empty()) {
    Stmt s(db_->get(), std::string("SELECT ") + kJobColumns + " FROM jobs WHERE idempotency_key = ? AND owner = ?", op);
    if (s.bind(1, job.idempotency_key).bind(2, job.owner).step()) {
      JobRecord old = job_from_row(s);
      if (old.scene_hash != job.scene_hash) {
        throw StoreError(Code::kAlreadyExists, "idempotency key \"" + job.idempotency_key + "\" was used by job " +
                                                   old.id + " for another scene (hash " + old.scene_hash + ")");
      }
      return {std::move(old), true};
    }
  }
  if (dedupe) {
    Stmt s(db_->get(),
           std::string("SELECT ") + kJobColumns +
               " FROM jobs WHERE scene_hash = ? AND owner = ? AND state NOT IN ('FAILED', 'CANCELLED') "
               "ORDER BY seq DESC LIMIT 1",
           op);
    if (s.bind(1, job.scene_hash).bind(2, job.owner).step()) {
      JobRecord old = job_from_row(s);
      // The key now names that job (if it had none), so that reusing it for another scene is refused.
      if (!job.idempotency_key.empty() && old.idempotency_key.empty()) {
        Stmt u(db_->get(), "UPDATE jobs SET idempotency_key = ? WHERE id = ?", op);
        u.bind(1, job.idempotency_key).bind(2, old.id).run();
        old.idempotency_key = job.idempotency_key;
        t.commit();
      }
      return {std::move(old), true};
    }
  }
  if (max_queued > 0) {
    Stmt s(db_->get(), "SELECT count(*) FROM jobs WHERE state = 'QUEUED' AND runs_on_worker = 1", op);
    const std::int64_t queued = s.step() ? s.int64(0) : 0;
    if (queued >= max_queued) {
      throw StoreError(Code::kResourceExhausted, "queue full: " + std::to_string(queued) + " jobs queued (limit " +
                                                     std::to_string(max_queued) + ", qdstard serve --max-queued)");
    }
  }
  if (job.parent_id.empty()) check_owner_jobs(db_->get(), job.owner, 1, limits.max_owner_jobs, op);
  insert_job(db_->get(), job, op);
  t.commit();
  return {std::move(job), false};
}

std::optional<JobRecord> Store::claim_next(int max_running_per_owner) {
  std::lock_guard lk(mu_);
  const std::string op = "claim_next";
  Txn t(db_->get(), true, op);
  Stmt s(db_->get(),
         std::string("SELECT ") + kJobColumns +
             " FROM jobs WHERE state = 'QUEUED' AND runs_on_worker = 1 AND (?1 <= 0 OR (SELECT count(*) FROM jobs AS r "
             "WHERE r.state = 'RUNNING' AND r.runs_on_worker = 1 AND r.owner = jobs.owner) < ?1) "
             "ORDER BY priority DESC, seq LIMIT 1",
         op);
  if (!s.bind(1, max_running_per_owner).step()) return std::nullopt;
  JobRecord j = job_from_row(s);
  const std::int64_t now = now_ms();
  if (j.started_ms == 0) j.started_ms = now;
  j.state = kRunning;
  j.attempts += 1;
  j.stalled_attempts += 1;
  Stmt u(db_->get(), "UPDATE jobs SET state = 'RUNNING', started_ms = ?, attempts = ?, stalled_attempts = ? WHERE id = ?", op);
  u.bind(1, j.started_ms).bind(2, j.attempts).bind(3, j.stalled_attempts).bind(4, j.id).run();
  insert_event(db_->get(), j.id, "state", kRunning, op);
  t.commit();
  return j;
}

std::optional<JobRecord> Store::get_job(const std::string& id) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), false, "get_job(" + id + ")");
  auto j = load_job(db_->get(), id, t.op());
  t.commit();
  return j;
}

std::vector<JobRecord> Store::list_jobs(const JobFilter& filter, int page_size, const std::string& page_token,
                                        std::string& next_page_token) {
  const std::int64_t after = parse_page_token(page_token);
  const int size = clamp_page_size(page_size);
  const Where w = job_where(filter);
  std::lock_guard lk(mu_);
  Txn t(db_->get(), false, "list_jobs");
  Stmt s(db_->get(), std::string("SELECT ") + kJobColumns + " FROM jobs" + w.sql + " AND seq > ? ORDER BY seq LIMIT ?",
         t.op());
  int i = 1;
  for (const auto& v : w.values) s.bind(i++, v);
  s.bind(i++, after);
  s.bind(i, size + 1);
  std::vector<JobRecord> out;
  next_page_token.clear();
  while (s.step()) {
    if (static_cast<int>(out.size()) == size) {
      next_page_token = std::to_string(out.back().seq);
      break;
    }
    out.push_back(job_from_row(s));
  }
  t.commit();
  return out;
}

std::int64_t Store::count_jobs(const JobFilter& filter) {
  const Where w = job_where(filter);
  std::lock_guard lk(mu_);
  Txn t(db_->get(), false, "count_jobs");
  Stmt s(db_->get(), "SELECT count(*) FROM jobs" + w.sql, t.op());
  int i = 1;
  for (const auto& v : w.values) s.bind(i++, v);
  const std::int64_t n = s.step() ? s.int64(0) : 0;
  t.commit();
  return n;
}

std::vector<Store::JobCount> Store::job_counts() {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), false, "job_counts");
  Stmt s(db_->get(), "SELECT state, runs_on_worker, count(*) FROM jobs GROUP BY state, runs_on_worker", t.op());
  std::vector<JobCount> out;
  while (s.step()) out.push_back({s.text(0), s.int64(1) != 0, s.int64(2)});
  t.commit();
  return out;
}

void Store::set_progress(const std::string& id, const std::string& progress_json) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), true, "set_progress(" + id + ")");
  Stmt s(db_->get(), "UPDATE jobs SET progress_json = ? WHERE id = ?", t.op());
  s.bind(1, progress_json).bind(2, id).run();
  if (sqlite::changes(db_->get()) == 0) throw StoreError(Code::kNotFound, t.op() + ": no job " + id);
  t.commit();
}

void Store::set_checkpoint(const std::string& id, const std::string& checkpoint) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), true, "set_checkpoint(" + id + ")");
  Stmt s(db_->get(), "UPDATE jobs SET checkpoint = ?, stalled_attempts = 0 WHERE id = ?", t.op());
  s.bind(1, checkpoint).bind(2, id).run();
  if (sqlite::changes(db_->get()) == 0) throw StoreError(Code::kNotFound, t.op() + ": no job " + id);
  insert_event(db_->get(), id, "checkpoint", checkpoint, t.op());
  t.commit();
}

void Store::add_snapshot(const std::string& id, const std::string& snapshot, std::int64_t size, const std::string& sha256) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), true, "add_snapshot(" + id + ")");
  JobRecord j = require_job(db_->get(), id, t.op());
  // Once each: a resumed run writes a snapshot again under its name, a restarted server may report it again.
  if (std::find(j.snapshots.begin(), j.snapshots.end(), snapshot) == j.snapshots.end()) j.snapshots.push_back(snapshot);
  Stmt s(db_->get(), "UPDATE jobs SET snapshots = ? WHERE id = ?", t.op());
  s.bind(1, strings_to_json(j.snapshots, "snapshot")).bind(2, id).run();
  if (size >= 0) {
    Stmt r(db_->get(), "INSERT OR REPLACE INTO snapshot_files (job_id, path, size, sha256) VALUES (?, ?, ?, ?)", t.op());
    r.bind(1, id).bind(2, snapshot).bind(3, size).bind(4, sha256).run();
  }
  t.commit();
}

std::optional<std::pair<std::int64_t, std::string>> Store::snapshot_record(const std::string& id, const std::string& snapshot) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), false, "snapshot_record(" + id + ")");
  Stmt s(db_->get(), "SELECT size, sha256 FROM snapshot_files WHERE job_id = ? AND path = ?", t.op());
  s.bind(1, id).bind(2, snapshot);
  std::optional<std::pair<std::int64_t, std::string>> out;
  if (s.step()) out = std::make_pair(s.int64(0), s.text(1));
  t.commit();
  return out;
}

void Store::add_event(const std::string& id, const std::string& kind, const std::string& message) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), true, "add_event(" + id + ")");
  {
    Stmt s(db_->get(), "SELECT 1 FROM jobs WHERE id = ?", t.op());
    if (!s.bind(1, id).step()) throw StoreError(Code::kNotFound, t.op() + ": no job " + id);
  }
  insert_event(db_->get(), id, kind, message, t.op());
  t.commit();
}

std::vector<EventRecord> Store::events(const std::string& id) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), false, "events(" + id + ")");
  {
    Stmt s(db_->get(), "SELECT 1 FROM jobs WHERE id = ?", t.op());
    if (!s.bind(1, id).step()) throw StoreError(Code::kNotFound, t.op() + ": no job " + id);
  }
  Stmt s(db_->get(), "SELECT time_ms, kind, message FROM events WHERE job_id = ? ORDER BY seq", t.op());
  s.bind(1, id);
  std::vector<EventRecord> out;
  while (s.step()) out.push_back({s.int64(0), s.text(1), s.text(2)});
  t.commit();
  return out;
}

void Store::mark_running(const std::string& id) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), true, "mark_running(" + id + ")");
  const JobRecord j = require_job(db_->get(), id, t.op());
  if (j.state == kRunning) return;  // already: nothing to change
  if (j.state != kQueued)
    throw StoreError(Code::kFailedPrecondition, t.op() + ": job " + id + " is " + j.state + ", not QUEUED");
  Stmt s(db_->get(), "UPDATE jobs SET state = 'RUNNING', started_ms = ? WHERE id = ?", t.op());
  s.bind(1, j.started_ms != 0 ? j.started_ms : now_ms()).bind(2, id).run();
  insert_event(db_->get(), id, "state", kRunning, t.op());
  t.commit();
}

void Store::finish_job(const std::string& id, const std::string& state, const std::string& error,
                       const std::string& summary_json, const std::optional<QdstarPoint>& point) {
  const std::string op = "finish_job(" + id + ")";
  if (!is_final_state(state))
    throw std::invalid_argument(op + ": state \"" + state + "\" is not COMPLETED, FAILED or CANCELLED");
  if (point && !point->job_id.empty() && point->job_id != id)
    throw std::invalid_argument(op + ": the Q_D* point names job " + point->job_id);
  std::lock_guard lk(mu_);
  Txn t(db_->get(), true, op);
  const JobRecord j = require_job(db_->get(), id, op);
  if (is_final_state(j.state))
    throw StoreError(Code::kFailedPrecondition, op + ": job " + id + " is already " + j.state);
  Stmt s(db_->get(), "UPDATE jobs SET state = ?, error = ?, summary_json = ?, finished_ms = ? WHERE id = ?", op);
  s.bind(1, state).bind(2, error).bind(3, summary_json).bind(4, now_ms()).bind(5, id).run();
  if (point) {
    const QdstarPoint& q = *point;
    Stmt p(db_->get(),
           "INSERT OR REPLACE INTO qdstar_points (job_id, material, impactor_material, target_radius, speed, "
           "angle_degrees, particles, qdstar, qdstar_uncertainty, q_rd_star, q_rd_star_uncertainty, rho0, status, "
           "runs) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
           op);
    p.bind(1, id).bind(2, q.material).bind(3, q.impactor_material).bind(4, q.target_radius).bind(5, q.speed);
    p.bind(6, q.angle_degrees).bind(7, q.particles).bind(8, q.qdstar).bind(9, q.qdstar_uncertainty);
    p.bind(10, q.q_rd_star).bind(11, q.q_rd_star_uncertainty).bind(12, q.rho0).bind(13, q.status).bind(14, q.runs);
    p.run();
  }
  insert_event(db_->get(), id, "state", error.empty() ? state : state + ": " + error, op);
  t.commit();
}

void Store::requeue(const std::string& id, const std::string& reason) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), true, "requeue(" + id + ")");
  const JobRecord j = require_job(db_->get(), id, t.op());
  if (j.state != kRunning)
    throw StoreError(Code::kFailedPrecondition, t.op() + ": job " + id + " is " + j.state + ", not RUNNING");
  Stmt s(db_->get(), "UPDATE jobs SET state = 'QUEUED' WHERE id = ?", t.op());
  s.bind(1, id).run();
  insert_event(db_->get(), id, "state", reason.empty() ? std::string(kQueued) : std::string(kQueued) + ": " + reason, t.op());
  t.commit();
}

std::vector<std::string> Store::requeue_all_running(const std::string& reason) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), true, "requeue_all_running");
  std::vector<std::string> ids;
  {
    Stmt s(db_->get(),
           "SELECT id FROM jobs WHERE state = 'RUNNING' AND runs_on_worker = 1 AND NOT (executor = 'slurm' AND slurm_job_id <> '') "
           "ORDER BY seq",
           t.op());
    while (s.step()) ids.push_back(s.text(0));
  }
  for (const auto& id : ids) {
    Stmt s(db_->get(), "UPDATE jobs SET state = 'QUEUED' WHERE id = ?", t.op());
    s.bind(1, id).run();
    insert_event(db_->get(), id, "restart", reason, t.op());
  }
  t.commit();
  return ids;
}

void Store::set_slurm_submission(const std::string& id, const std::string& slurm_job_id) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), true, "set_slurm_submission(" + id + ")");
  const JobRecord j = require_job(db_->get(), id, t.op());
  if (j.state != kRunning) throw StoreError(Code::kFailedPrecondition, t.op() + ": job " + id + " is " + j.state + ", not RUNNING");
  Stmt s(db_->get(), "UPDATE jobs SET executor = 'slurm', slurm_job_id = ?, slurm_submissions = slurm_submissions + 1 WHERE id = ?", t.op());
  s.bind(1, slurm_job_id).bind(2, id).run();
  insert_event(db_->get(), id, "message", "submitted to Slurm as batch job " + slurm_job_id + " (submission " +
                                               std::to_string(j.slurm_submissions + 1) + ")", t.op());
  t.commit();
}

JobRecord Store::request_cancel(const std::string& id) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), true, "request_cancel(" + id + ")");
  JobRecord j = require_job(db_->get(), id, t.op());
  if (is_final_state(j.state))
    throw StoreError(Code::kFailedPrecondition, t.op() + ": job " + id + " is already " + j.state);
  if (j.state == kQueued) {
    j.state = kCancelled;
    j.finished_ms = now_ms();
    j.cancel_requested = true;
    Stmt s(db_->get(), "UPDATE jobs SET state = 'CANCELLED', finished_ms = ?, cancel_requested = 1 WHERE id = ?", t.op());
    s.bind(1, j.finished_ms).bind(2, id).run();
    insert_event(db_->get(), id, "state", kCancelled, t.op());
  } else if (!j.cancel_requested) {
    j.cancel_requested = true;
    Stmt s(db_->get(), "UPDATE jobs SET cancel_requested = 1 WHERE id = ?", t.op());
    s.bind(1, id).run();
    insert_event(db_->get(), id, "message", "cancel requested", t.op());
  }
  t.commit();
  return j;
}

bool Store::cancel_requested(const std::string& id) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), false, "cancel_requested(" + id + ")");
  Stmt s(db_->get(), "SELECT cancel_requested FROM jobs WHERE id = ?", t.op());
  if (!s.bind(1, id).step()) throw StoreError(Code::kNotFound, t.op() + ": no job " + id);
  const bool r = s.int64(0) != 0;
  t.commit();
  return r;
}

}  // namespace qdstar::storage
