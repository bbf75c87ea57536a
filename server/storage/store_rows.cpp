// qdstar storage: rows of the job store (see store_rows.hpp).
#include "storage/store_rows.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <utility>

#include <nlohmann/json.hpp>

namespace qdstar::storage::rows {
namespace {

using Code = StoreError::Code;
using nlohmann::json;
using sqlite::Stmt;

std::string dump_json(const json& j, const std::string& what) {
  try {
    return j.dump();
  } catch (const json::exception& e) {
    throw std::invalid_argument(what + ": not valid UTF-8 (" + e.what() + ")");
  }
}

}  // namespace

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// ---- JSON columns --------------------------------------------------------------------------------

std::string labels_to_json(const std::map<std::string, std::string>& labels) {
  return dump_json(json(labels), "labels");
}
std::string strings_to_json(const std::vector<std::string>& v, const std::string& what) {
  return dump_json(json(v), what);
}

std::map<std::string, std::string> labels_from_json(const std::string& text, const std::string& where) {
  try {
    return json::parse(text).get<std::map<std::string, std::string>>();
  } catch (const json::exception& e) {
    throw StoreError(Code::kInternal, where + ": labels column is not a JSON object of strings: " + e.what());
  }
}
std::vector<std::string> strings_from_json(const std::string& text, const std::string& where) {
  try {
    return json::parse(text).get<std::vector<std::string>>();
  } catch (const json::exception& e) {
    throw StoreError(Code::kInternal, where + ": column is not a JSON array of strings: " + e.what());
  }
}

// ---- rows ----------------------------------------------------------------------------------------

JobRecord job_from_row(const Stmt& s) {
  JobRecord j;
  j.id = s.text(0);
  j.state = s.text(1);
  j.kind = s.text(2);
  j.scene_json = s.text(3);
  j.scene_hash = s.text(4);
  j.idempotency_key = s.text(5);
  j.priority = s.int32(6);
  j.labels = labels_from_json(s.text(7), "job " + j.id);
  j.parent_id = s.text(8);
  j.sweep_id = s.text(9);
  j.particles = s.int64(10);
  j.seq = s.int64(11);
  j.created_ms = s.int64(12);
  j.started_ms = s.int64(13);
  j.finished_ms = s.int64(14);
  j.attempts = s.int32(15);
  j.error = s.text(16);
  j.progress_json = s.text(17);
  j.summary_json = s.text(18);
  j.checkpoint = s.text(19);
  j.snapshots = strings_from_json(s.text(20), "job " + j.id + " snapshots");
  j.runs_on_worker = s.int64(21) != 0;
  j.cancel_requested = s.int64(22) != 0;
  j.stalled_attempts = s.int32(23);
  j.owner = s.text(24);
  j.executor = s.text(25);
  j.slurm_job_id = s.text(26);
  j.slurm_submissions = s.int32(27);
  return j;
}

std::optional<JobRecord> load_job(sqlite3* db, const std::string& id, const std::string& op) {
  Stmt s(db, std::string("SELECT ") + kJobColumns + " FROM jobs WHERE id = ?", op);
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return job_from_row(s);
}

JobRecord require_job(sqlite3* db, const std::string& id, const std::string& op) {
  auto j = load_job(db, id, op);
  if (!j) throw StoreError(Code::kNotFound, op + ": no job " + id);
  return std::move(*j);
}

void insert_event(sqlite3* db, const std::string& id, const std::string& kind, const std::string& message,
                  const std::string& op) {
  Stmt s(db, "INSERT INTO events (job_id, time_ms, kind, message) VALUES (?, ?, ?, ?)", op);
  s.bind(1, id).bind(2, now_ms()).bind(3, kind).bind(4, message).run();
}

/// Insert `j` as a new QUEUED job (seq and created_ms assigned) with its "state" event.
void insert_job(sqlite3* db, JobRecord& j, const std::string& op) {
  if (j.id.empty()) throw std::invalid_argument(op + ": job id is empty");
  j.state = kQueued;
  j.created_ms = now_ms();
  j.started_ms = 0;
  j.finished_ms = 0;
  j.attempts = 0;
  j.stalled_attempts = 0;
  j.cancel_requested = false;
  if (!j.parent_id.empty()) {
    Stmt p(db, "SELECT 1 FROM jobs WHERE id = ?", op);
    if (!p.bind(1, j.parent_id).step())
      throw StoreError(Code::kNotFound, op + ": parent job " + j.parent_id + " of job " + j.id + " not found");
  }
  if (!j.sweep_id.empty()) {
    Stmt p(db, "SELECT 1 FROM sweeps WHERE id = ?", op);
    if (!p.bind(1, j.sweep_id).step())
      throw StoreError(Code::kNotFound, op + ": sweep " + j.sweep_id + " of job " + j.id + " not found");
  }
  {
    Stmt dup(db, "SELECT 1 FROM jobs WHERE id = ?", op);
    if (dup.bind(1, j.id).step()) throw StoreError(Code::kAlreadyExists, op + ": job id " + j.id + " already exists");
  }
  Stmt s(db,
         "INSERT INTO jobs (id, state, kind, scene_json, scene_hash, idempotency_key, priority, labels, parent_id, "
         "sweep_id, particles, created_ms, started_ms, finished_ms, attempts, error, progress_json, summary_json, "
         "checkpoint, snapshots, runs_on_worker, cancel_requested, owner) "
         "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, 0, 0, 0, ?, ?, ?, ?, ?, ?, 0, ?)",
         op);
  s.bind(1, j.id).bind(2, j.state).bind(3, j.kind).bind(4, j.scene_json).bind(5, j.scene_hash);
  s.bind(6, j.idempotency_key).bind(7, j.priority).bind(8, labels_to_json(j.labels)).bind_ref(9, j.parent_id);
  s.bind_ref(10, j.sweep_id).bind(11, j.particles).bind(12, j.created_ms).bind(13, j.error);
  s.bind(14, j.progress_json).bind(15, j.summary_json).bind(16, j.checkpoint);
  s.bind(17, strings_to_json(j.snapshots, "snapshots")).bind(18, j.runs_on_worker).bind(19, j.owner);
  s.run();
  j.seq = sqlite::last_insert_rowid(db);
  insert_event(db, j.id, "state", kQueued, op);
}

void check_owner_jobs(sqlite3* db, const std::string& owner, std::int64_t adding, std::int64_t limit,
                      const std::string& op) {
  if (limit <= 0) return;
  Stmt s(db, "SELECT count(*) FROM jobs WHERE owner = ? AND parent_id IS NULL AND state IN ('QUEUED', 'RUNNING')", op);
  const std::int64_t n = s.bind(1, owner).step() ? s.int64(0) : 0;
  if (n + adding > limit)
    throw StoreError(Code::kResourceExhausted,
                     (owner.empty() ? std::string("the local operator") : "user " + owner) + " has " + std::to_string(n) +
                         " unfinished jobs (queued or running; a search counts once)" +
                         (adding > 1 ? " and this adds " + std::to_string(adding) : std::string()) +
                         ": the limit per user is " + std::to_string(limit) + " (qdstard serve --max-jobs-per-user)");
}

/// A row of kSweepColumns starting at column `o`.
SweepRecord sweep_from_row(const Stmt& s, int o) {
  SweepRecord w;
  w.id = s.text(o + 0);
  w.name = s.text(o + 1);
  w.state = s.text(o + 2);
  w.request_json = s.text(o + 3);
  w.request_hash = s.text(o + 4);
  w.idempotency_key = s.text(o + 5);
  w.priority = s.int32(o + 6);
  w.labels = labels_from_json(s.text(o + 7), "sweep " + w.id);
  w.created_ms = s.int64(o + 8);
  w.finished_ms = s.int64(o + 9);
  w.job_ids = strings_from_json(s.text(o + 10), "sweep " + w.id + " job_ids");
  w.owner = s.text(o + 11);
  return w;
}

std::optional<SweepRecord> load_sweep(sqlite3* db, const std::string& id, const std::string& op) {
  Stmt s(db, std::string("SELECT ") + kSweepColumns + " FROM sweeps WHERE id = ?", op);
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return sweep_from_row(s);
}

// ---- filters and pages ---------------------------------------------------------------------------

/// seq after which a page starts: 0 for "", else the decimal text the previous page returned.
std::int64_t parse_page_token(const std::string& token) {
  if (token.empty()) return 0;
  std::int64_t v = 0;
  const char* end = token.data() + token.size();
  const auto [p, ec] = std::from_chars(token.data(), end, v);
  if (ec != std::errc() || p != end || v <= 0 || token[0] == '+' || token[0] == '-')
    throw std::invalid_argument("page_token: \"" + token + "\" is not a token this server returned");
  return v;
}

int clamp_page_size(int page_size) {
  if (page_size <= 0) return Store::kDefaultPageSize;
  return std::min(page_size, Store::kMaxPageSize);
}

void check_states(const std::vector<std::string>& states, const char* what) {
  for (const auto& s : states) {
    if (s != kQueued && s != kRunning && !is_final_state(s))
      throw std::invalid_argument(std::string(what) + ": unknown state \"" + s + "\"");
  }
}

Where job_where(const JobFilter& f) {
  check_states(f.states, "filter.states");
  Where w;
  w.sql = " WHERE 1";
  if (!f.states.empty()) {
    w.sql += " AND state IN (";
    for (std::size_t i = 0; i < f.states.size(); ++i) {
      w.sql += i == 0 ? "?" : ", ?";
      w.values.push_back(f.states[i]);
    }
    w.sql += ")";
  }
  if (!f.kind.empty()) {
    w.sql += " AND kind = ?";
    w.values.push_back(f.kind);
  }
  if (!f.sweep_id.empty()) {
    w.sql += " AND sweep_id = ?";
    w.values.push_back(f.sweep_id);
  }
  if (!f.parent_id.empty()) {
    w.sql += " AND parent_id = ?";
    w.values.push_back(f.parent_id);
  }
  if (f.owner) {
    w.sql += " AND owner = ?";
    w.values.push_back(*f.owner);
  }
  for (const auto& [k, v] : f.labels) {
    // Compare as text: json_each yields a JSON string label as its text value.
    w.sql += " AND EXISTS (SELECT 1 FROM json_each(jobs.labels) AS l WHERE l.key = ? AND l.type = 'text' "
             "AND l.value = ?)";
    w.values.push_back(k);
    w.values.push_back(v);
  }
  return w;
}

}  // namespace qdstar::storage::rows
