// qdstar storage: the job store's repository: every Store method as one transaction with prepared
// statements (storage/sqlite.hpp), on a schema kept by storage/migrations.hpp. See store.hpp for the
// behaviour.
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

SubmitResult Store::submit_job(JobRecord job, std::int64_t max_queued, bool dedupe) {
  std::lock_guard lk(mu_);
  const std::string op = "submit_job(" + job.id + ")";
  Txn t(db_->get(), true, op);
  if (!job.idempotency_key.empty()) {
    Stmt s(db_->get(), std::string("SELECT ") + kJobColumns + " FROM jobs WHERE idempotency_key = ?", op);
    if (s.bind(1, job.idempotency_key).step()) {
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
               " FROM jobs WHERE scene_hash = ? AND state NOT IN ('FAILED', 'CANCELLED') ORDER BY seq DESC LIMIT 1",
           op);
    if (s.bind(1, job.scene_hash).step()) {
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
                                                     std::to_string(max_queued) + ")");
    }
  }
  insert_job(db_->get(), job, op);
  t.commit();
  return {std::move(job), false};
}

std::optional<JobRecord> Store::claim_next() {
  std::lock_guard lk(mu_);
  const std::string op = "claim_next";
  Txn t(db_->get(), true, op);
  Stmt s(db_->get(),
         std::string("SELECT ") + kJobColumns +
             " FROM jobs WHERE state = 'QUEUED' AND runs_on_worker = 1 ORDER BY priority DESC, seq LIMIT 1",
         op);
  if (!s.step()) return std::nullopt;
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
  j.snapshots.push_back(snapshot);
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
    Stmt s(db_->get(), "SELECT id FROM jobs WHERE state = 'RUNNING' AND runs_on_worker = 1 ORDER BY seq", t.op());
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

// ---- sweeps --------------------------------------------------------------------------------------

SweepRecord Store::submit_sweep(SweepRecord sweep, std::vector<JobRecord> jobs, bool& existing) {
  const std::string op = "submit_sweep(" + sweep.id + ")";
  if (sweep.id.empty()) throw std::invalid_argument(op + ": sweep id is empty");
  std::lock_guard lk(mu_);
  Txn t(db_->get(), true, op);
  existing = false;
  if (!sweep.idempotency_key.empty()) {
    Stmt s(db_->get(), std::string("SELECT ") + kSweepColumns + " FROM sweeps WHERE idempotency_key = ?", op);
    if (s.bind(1, sweep.idempotency_key).step()) {
      SweepRecord old = sweep_from_row(s);
      if (old.request_hash != sweep.request_hash) {
        throw StoreError(Code::kAlreadyExists, "idempotency key \"" + sweep.idempotency_key + "\" was used by sweep " +
                                                   old.id + " for another request (hash " + old.request_hash + ")");
      }
      existing = true;
      return old;
    }
  }
  {
    Stmt dup(db_->get(), "SELECT 1 FROM sweeps WHERE id = ?", op);
    if (dup.bind(1, sweep.id).step())
      throw StoreError(Code::kAlreadyExists, op + ": sweep id " + sweep.id + " already exists");
  }
  sweep.state = kQueued;
  sweep.created_ms = now_ms();
  sweep.finished_ms = 0;
  sweep.job_ids.clear();
  for (const auto& j : jobs) sweep.job_ids.push_back(j.id);
  {
    Stmt s(db_->get(),
           "INSERT INTO sweeps (id, name, state, request_json, request_hash, idempotency_key, priority, labels, "
           "created_ms, finished_ms, job_ids) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, 0, ?)",
           op);
    s.bind(1, sweep.id).bind(2, sweep.name).bind(3, sweep.state).bind(4, sweep.request_json);
    s.bind(5, sweep.request_hash).bind(6, sweep.idempotency_key).bind(7, sweep.priority);
    s.bind(8, labels_to_json(sweep.labels)).bind(9, sweep.created_ms);
    s.bind(10, strings_to_json(sweep.job_ids, "job_ids")).run();
  }
  for (auto& j : jobs) {
    j.sweep_id = sweep.id;
    insert_job(db_->get(), j, op);
  }
  t.commit();
  return sweep;
}

std::optional<SweepRecord> Store::get_sweep(const std::string& id) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), false, "get_sweep(" + id + ")");
  auto w = load_sweep(db_->get(), id, t.op());
  t.commit();
  return w;
}

std::vector<SweepRecord> Store::list_sweeps(const std::vector<std::string>& states, int page_size,
                                            const std::string& page_token, std::string& next_page_token) {
  const std::int64_t after = parse_page_token(page_token);
  const int size = clamp_page_size(page_size);
  check_states(states, "states");
  std::string sql = std::string("SELECT seq, ") + kSweepColumns + " FROM sweeps WHERE seq > ?";
  if (!states.empty()) {
    sql += " AND state IN (";
    for (std::size_t i = 0; i < states.size(); ++i) sql += i == 0 ? "?" : ", ?";
    sql += ")";
  }
  sql += " ORDER BY seq LIMIT ?";
  std::lock_guard lk(mu_);
  Txn t(db_->get(), false, "list_sweeps");
  Stmt s(db_->get(), sql, t.op());
  int i = 1;
  s.bind(i++, after);
  for (const auto& st : states) s.bind(i++, st);
  s.bind(i, size + 1);
  std::vector<SweepRecord> out;
  std::int64_t last_seq = 0;
  next_page_token.clear();
  while (s.step()) {
    if (static_cast<int>(out.size()) == size) {
      next_page_token = std::to_string(last_seq);
      break;
    }
    last_seq = s.int64(0);
    out.push_back(sweep_from_row(s, 1));
  }
  t.commit();
  return out;
}

void Store::refresh_sweep(const std::string& id) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), true, "refresh_sweep(" + id + ")");
  auto w = load_sweep(db_->get(), id, t.op());
  if (!w) throw StoreError(Code::kNotFound, t.op() + ": no sweep " + id);
  std::size_t n = 0, n_final = 0, failed = 0, cancelled = 0, started = 0;
  {
    Stmt s(db_->get(), "SELECT state FROM jobs WHERE id IN (SELECT value FROM json_each(?))", t.op());
    s.bind(1, strings_to_json(w->job_ids, "job_ids"));
    while (s.step()) {
      const std::string st = s.text(0);
      ++n;
      if (st != kQueued) ++started;
      if (is_final_state(st)) ++n_final;
      if (st == kFailed) ++failed;
      if (st == kCancelled) ++cancelled;
    }
  }
  if (n != w->job_ids.size()) {
    throw StoreError(Code::kInternal, t.op() + ": sweep lists " + std::to_string(w->job_ids.size()) +
                                          " jobs but " + std::to_string(n) + " exist");
  }
  std::string state = kQueued;
  if (n_final == n) {
    state = failed > 0 ? kFailed : cancelled > 0 ? kCancelled : kCompleted;
  } else if (started > 0) {
    state = kRunning;
  }
  if (state != w->state) {
    const std::int64_t finished = is_final_state(state) ? (w->finished_ms != 0 ? w->finished_ms : now_ms()) : 0;
    Stmt s(db_->get(), "UPDATE sweeps SET state = ?, finished_ms = ? WHERE id = ?", t.op());
    s.bind(1, state).bind(2, finished).bind(3, id).run();
  }
  t.commit();
}

// ---- Q_D* points and health ----------------------------------------------------------------------

std::vector<QdstarPoint> Store::query_points(const std::string& material, double speed, double angle_degrees,
                                             std::int64_t particles, double tolerance) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), false, "query_points(" + material + ")");
  // Relative tolerance, symmetric: |x - want| <= tolerance * max(|x|, |want|) (0: exact match).
  Stmt s(db_->get(),
         "SELECT job_id, material, impactor_material, target_radius, speed, angle_degrees, particles, qdstar, "
         "qdstar_uncertainty, q_rd_star, q_rd_star_uncertainty, rho0, status, runs FROM qdstar_points "
         "WHERE material = ?1 AND abs(speed - ?2) <= ?4 * max(abs(speed), abs(?2)) "
         "AND abs(angle_degrees - ?3) <= ?4 * max(abs(angle_degrees), abs(?3)) "
         "AND (?5 = 0 OR particles = ?5) ORDER BY target_radius, particles, job_id",
         t.op());
  s.bind(1, material).bind(2, speed).bind(3, angle_degrees).bind(4, tolerance).bind(5, particles);
  std::vector<QdstarPoint> out;
  while (s.step()) {
    QdstarPoint q;
    q.job_id = s.text(0);
    q.material = s.text(1);
    q.impactor_material = s.text(2);
    q.target_radius = s.real(3);
    q.speed = s.real(4);
    q.angle_degrees = s.real(5);
    q.particles = s.int64(6);
    q.qdstar = s.real(7);
    q.qdstar_uncertainty = s.real(8);
    q.q_rd_star = s.real(9);
    q.q_rd_star_uncertainty = s.real(10);
    q.rho0 = s.real(11);
    q.status = s.text(12);
    q.runs = s.int32(13);
    out.push_back(std::move(q));
  }
  t.commit();
  return out;
}

std::string Store::integrity_check() {
  std::lock_guard lk(mu_);
  Stmt s(db_->get(), "PRAGMA integrity_check", "integrity_check");
  std::string out;
  while (s.step()) {
    if (!out.empty()) out += "\n";
    out += s.text(0);
  }
  return out;
}

}  // namespace qdstar::storage
