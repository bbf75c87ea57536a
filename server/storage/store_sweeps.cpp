// qdstar storage: the job store's sweeps, Q_D* points and health check (the jobs are in store.cpp):
// every Store method as one transaction with prepared statements (storage/sqlite.hpp). See store.hpp
// for the behaviour.
#include <algorithm>
#include <utility>

#include "storage/sqlite.hpp"
#include "storage/store.hpp"
#include "storage/store_rows.hpp"

namespace qdstar::storage {
namespace {

using Code = StoreError::Code;
using sqlite::Stmt;
using sqlite::Txn;
using namespace rows;

}  // namespace

// ---- sweeps --------------------------------------------------------------------------------------

SweepRecord Store::submit_sweep(SweepRecord sweep, std::vector<JobRecord> jobs, bool& existing,
                                std::int64_t max_owner_jobs) {
  const std::string op = "submit_sweep(" + sweep.id + ")";
  if (sweep.id.empty()) throw std::invalid_argument(op + ": sweep id is empty");
  std::lock_guard lk(mu_);
  Txn t(db_->get(), true, op);
  existing = false;
  if (!sweep.idempotency_key.empty()) {
    Stmt s(db_->get(), std::string("SELECT ") + kSweepColumns + " FROM sweeps WHERE idempotency_key = ? AND owner = ?", op);
    if (s.bind(1, sweep.idempotency_key).bind(2, sweep.owner).step()) {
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
  check_owner_jobs(db_->get(), sweep.owner, static_cast<std::int64_t>(jobs.size()), max_owner_jobs, op);
  sweep.state = kQueued;
  sweep.created_ms = now_ms();
  sweep.finished_ms = 0;
  sweep.job_ids.clear();
  for (const auto& j : jobs) sweep.job_ids.push_back(j.id);
  {
    Stmt s(db_->get(),
           "INSERT INTO sweeps (id, name, state, request_json, request_hash, idempotency_key, priority, labels, "
           "created_ms, finished_ms, job_ids, owner) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, 0, ?, ?)",
           op);
    s.bind(1, sweep.id).bind(2, sweep.name).bind(3, sweep.state).bind(4, sweep.request_json);
    s.bind(5, sweep.request_hash).bind(6, sweep.idempotency_key).bind(7, sweep.priority);
    s.bind(8, labels_to_json(sweep.labels)).bind(9, sweep.created_ms);
    s.bind(10, strings_to_json(sweep.job_ids, "job_ids")).bind(11, sweep.owner).run();
  }
  for (auto& j : jobs) {
    j.sweep_id = sweep.id;
    j.owner = sweep.owner;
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
                                            const std::string& page_token, std::string& next_page_token,
                                            const std::optional<std::string>& owner) {
  const std::int64_t after = parse_page_token(page_token);
  const int size = clamp_page_size(page_size);
  check_states(states, "states");
  std::string sql = std::string("SELECT seq, ") + kSweepColumns + " FROM sweeps WHERE seq > ?";
  if (!states.empty()) {
    sql += " AND state IN (";
    for (std::size_t i = 0; i < states.size(); ++i) sql += i == 0 ? "?" : ", ?";
    sql += ")";
  }
  if (owner) sql += " AND owner = ?";
  sql += " ORDER BY seq LIMIT ?";
  std::lock_guard lk(mu_);
  Txn t(db_->get(), false, "list_sweeps");
  Stmt s(db_->get(), sql, t.op());
  int i = 1;
  s.bind(i++, after);
  for (const auto& st : states) s.bind(i++, st);
  if (owner) s.bind(i++, *owner);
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
                                             std::int64_t particles, double tolerance,
                                             const std::optional<std::string>& owner) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), false, "query_points(" + material + ")");
  // Relative tolerance, symmetric: |x - want| <= tolerance * max(|x|, |want|) (0: exact match).
  Stmt s(db_->get(),
         "SELECT job_id, material, impactor_material, target_radius, speed, angle_degrees, particles, qdstar, "
         "qdstar_uncertainty, q_rd_star, q_rd_star_uncertainty, rho0, status, runs FROM qdstar_points "
         "WHERE material = ?1 AND abs(speed - ?2) <= ?4 * max(abs(speed), abs(?2)) "
         "AND abs(angle_degrees - ?3) <= ?4 * max(abs(angle_degrees), abs(?3)) "
         "AND (?5 = 0 OR particles = ?5) "
         "AND (?6 = 0 OR job_id IN (SELECT id FROM jobs WHERE owner = ?7)) ORDER BY target_radius, particles, job_id",
         t.op());
  s.bind(1, material).bind(2, speed).bind(3, angle_degrees).bind(4, tolerance).bind(5, particles);
  s.bind(6, owner.has_value()).bind(7, owner.value_or(""));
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
