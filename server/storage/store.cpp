// qdstar storage: the SQLite job store (C API): connection set-up, schema migrations, and every
// Store method as one transaction with prepared statements. See store.hpp for the behaviour.
#include "storage/store.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <limits>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

namespace qdstar::storage {

bool is_final_state(const std::string& state) {
  return state == kCompleted || state == kFailed || state == kCancelled;
}

namespace {

using Code = StoreError::Code;
using nlohmann::json;

// ---- schema --------------------------------------------------------------------------------------

// Migrations, in order: migration i (0-based) takes a file from user_version i to i + 1. Never edit
// a released entry; append a new one. Each runs in its own transaction together with the
// PRAGMA user_version update, so a file is always at exactly one version.
//
// Empty references (parent_id, sweep_id) are stored as NULL so that the foreign keys hold.
constexpr const char* kMigrations[] = {
    // 1: sweeps, jobs, events, Q_D* points.
    R"sql(
CREATE TABLE sweeps (
  seq             INTEGER PRIMARY KEY AUTOINCREMENT,  -- insertion order, the page token
  id              TEXT    NOT NULL UNIQUE,
  name            TEXT    NOT NULL DEFAULT '',
  state           TEXT    NOT NULL CHECK (state IN ('QUEUED','RUNNING','COMPLETED','FAILED','CANCELLED')),
  request_json    TEXT    NOT NULL DEFAULT '',
  request_hash    TEXT    NOT NULL DEFAULT '',
  idempotency_key TEXT    NOT NULL DEFAULT '',
  priority        INTEGER NOT NULL DEFAULT 0,
  labels          TEXT    NOT NULL DEFAULT '{}',      -- JSON object of strings
  created_ms      INTEGER NOT NULL,                   -- Unix time, ms
  finished_ms     INTEGER NOT NULL DEFAULT 0,         -- Unix time, ms; 0 = not yet
  job_ids         TEXT    NOT NULL DEFAULT '[]'       -- JSON array: its search jobs in point order
);
CREATE UNIQUE INDEX sweeps_idempotency ON sweeps(idempotency_key) WHERE idempotency_key <> '';
CREATE INDEX sweeps_state ON sweeps(state, seq);

CREATE TABLE jobs (
  seq              INTEGER PRIMARY KEY AUTOINCREMENT, -- insertion order (FIFO), the page token
  id               TEXT    NOT NULL UNIQUE,
  state            TEXT    NOT NULL CHECK (state IN ('QUEUED','RUNNING','COMPLETED','FAILED','CANCELLED')),
  kind             TEXT    NOT NULL DEFAULT '',
  scene_json       TEXT    NOT NULL DEFAULT '',
  scene_hash       TEXT    NOT NULL DEFAULT '',
  idempotency_key  TEXT    NOT NULL DEFAULT '',
  priority         INTEGER NOT NULL DEFAULT 0,
  labels           TEXT    NOT NULL DEFAULT '{}',     -- JSON object of strings
  parent_id        TEXT    REFERENCES jobs(id),       -- NULL = none
  sweep_id         TEXT    REFERENCES sweeps(id),     -- NULL = none
  particles        INTEGER NOT NULL DEFAULT 0,
  created_ms       INTEGER NOT NULL,                  -- Unix time, ms
  started_ms       INTEGER NOT NULL DEFAULT 0,        -- Unix time, ms; 0 = not yet
  finished_ms      INTEGER NOT NULL DEFAULT 0,        -- Unix time, ms; 0 = not yet
  attempts         INTEGER NOT NULL DEFAULT 0,
  error            TEXT    NOT NULL DEFAULT '',
  progress_json    TEXT    NOT NULL DEFAULT '',
  summary_json     TEXT    NOT NULL DEFAULT '',
  checkpoint       TEXT    NOT NULL DEFAULT '',       -- relative to the data directory
  snapshots        TEXT    NOT NULL DEFAULT '[]',     -- JSON array of paths relative to the data directory
  runs_on_worker   INTEGER NOT NULL DEFAULT 1 CHECK (runs_on_worker IN (0, 1)),
  cancel_requested INTEGER NOT NULL DEFAULT 0 CHECK (cancel_requested IN (0, 1))
);
CREATE INDEX jobs_claim ON jobs(state, runs_on_worker, priority DESC, seq);
CREATE INDEX jobs_scene_hash ON jobs(scene_hash);
CREATE UNIQUE INDEX jobs_idempotency ON jobs(idempotency_key) WHERE idempotency_key <> '';
CREATE INDEX jobs_sweep ON jobs(sweep_id);
CREATE INDEX jobs_parent ON jobs(parent_id);

CREATE TABLE events (
  seq     INTEGER PRIMARY KEY AUTOINCREMENT,
  job_id  TEXT    NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
  time_ms INTEGER NOT NULL,                           -- Unix time, ms
  kind    TEXT    NOT NULL,
  message TEXT    NOT NULL DEFAULT ''
);
CREATE INDEX events_job ON events(job_id, seq);

CREATE TABLE qdstar_points (
  job_id                TEXT    PRIMARY KEY REFERENCES jobs(id) ON DELETE CASCADE,
  material              TEXT    NOT NULL,
  impactor_material     TEXT    NOT NULL DEFAULT '',
  target_radius         REAL    NOT NULL,             -- m
  speed                 REAL    NOT NULL,             -- m/s
  angle_degrees         REAL    NOT NULL,             -- degrees
  particles             INTEGER NOT NULL,             -- target resolution
  qdstar                REAL    NOT NULL,             -- J/kg
  qdstar_uncertainty    REAL    NOT NULL,             -- J/kg
  q_rd_star             REAL    NOT NULL,             -- J/kg
  q_rd_star_uncertainty REAL    NOT NULL,             -- J/kg
  rho0                  REAL    NOT NULL,             -- kg/m^3
  status                TEXT    NOT NULL DEFAULT '',
  runs                  INTEGER NOT NULL DEFAULT 0
);
CREATE INDEX qdstar_points_lookup ON qdstar_points(material, speed, angle_degrees);
)sql",
    // 2: the uncertainties and Q*_RD of a Q_D* point may be unknown (NULL, read back as NaN): a
    // resolution-limited search with three window runs has an estimate but no fit uncertainty.
    R"sql(
CREATE TABLE qdstar_points_v2 (
  job_id                TEXT    PRIMARY KEY REFERENCES jobs(id) ON DELETE CASCADE,
  material              TEXT    NOT NULL,
  impactor_material     TEXT    NOT NULL DEFAULT '',
  target_radius         REAL    NOT NULL,             -- m
  speed                 REAL    NOT NULL,             -- m/s
  angle_degrees         REAL    NOT NULL,             -- degrees
  particles             INTEGER NOT NULL,             -- target resolution
  qdstar                REAL    NOT NULL,             -- J/kg
  qdstar_uncertainty    REAL,                         -- J/kg, NULL = unknown
  q_rd_star             REAL,                         -- J/kg, NULL = unknown
  q_rd_star_uncertainty REAL,                         -- J/kg, NULL = unknown
  rho0                  REAL    NOT NULL,             -- kg/m^3
  status                TEXT    NOT NULL DEFAULT '',
  runs                  INTEGER NOT NULL DEFAULT 0
);
INSERT INTO qdstar_points_v2 SELECT job_id, material, impactor_material, target_radius, speed, angle_degrees,
  particles, qdstar, qdstar_uncertainty, q_rd_star, q_rd_star_uncertainty, rho0, status, runs FROM qdstar_points;
DROP TABLE qdstar_points;
ALTER TABLE qdstar_points_v2 RENAME TO qdstar_points;
CREATE INDEX qdstar_points_lookup ON qdstar_points(material, speed, angle_degrees);
)sql",
};

constexpr int kSchemaVersion = static_cast<int>(std::size(kMigrations));

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// ---- SQLite plumbing -----------------------------------------------------------------------------

/// A prepared statement; bind() takes 1-based positions; step() is true while rows come.
class Stmt {
 public:
  Stmt(sqlite3* db, std::string_view sql, std::string op) : db_(db), op_(std::move(op)) {
    const int rc = sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &stmt_, nullptr);
    if (rc != SQLITE_OK) fail("prepare");
  }
  ~Stmt() { sqlite3_finalize(stmt_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& bind(int i, const std::string& v) {
    return check_bind(sqlite3_bind_text64(stmt_, i, v.data(), v.size(), SQLITE_TRANSIENT, SQLITE_UTF8));
  }
  Stmt& bind(int i, const char* v) { return bind(i, std::string(v)); }
  Stmt& bind(int i, std::int64_t v) { return check_bind(sqlite3_bind_int64(stmt_, i, v)); }
  Stmt& bind(int i, int v) { return check_bind(sqlite3_bind_int64(stmt_, i, v)); }
  Stmt& bind(int i, bool v) { return check_bind(sqlite3_bind_int64(stmt_, i, v ? 1 : 0)); }
  Stmt& bind(int i, double v) { return check_bind(sqlite3_bind_double(stmt_, i, v)); }
  /// Text, or NULL when empty (references to other rows).
  Stmt& bind_ref(int i, const std::string& v) {
    return v.empty() ? check_bind(sqlite3_bind_null(stmt_, i)) : bind(i, v);
  }

  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail("step");
  }
  /// Run a statement that returns no rows.
  void run() {
    while (step()) {
    }
  }

  std::string text(int col) const {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, col));
    if (p == nullptr) return {};
    return std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)));
  }
  std::int64_t int64(int col) const { return sqlite3_column_int64(stmt_, col); }
  int int32(int col) const { return static_cast<int>(sqlite3_column_int64(stmt_, col)); }
  /// A REAL column; NULL (how SQLite stores a bound NaN) reads as NaN.
  double real(int col) const {
    return sqlite3_column_type(stmt_, col) == SQLITE_NULL ? std::numeric_limits<double>::quiet_NaN()
                                                          : sqlite3_column_double(stmt_, col);
  }

 private:
  Stmt& check_bind(int rc) {
    if (rc != SQLITE_OK) fail("bind");
    return *this;
  }
  [[noreturn]] void fail(const char* stage) const {
    const int code = sqlite3_extended_errcode(db_);
    const Code c = (code == SQLITE_CONSTRAINT_UNIQUE || code == SQLITE_CONSTRAINT_PRIMARYKEY) ? Code::kAlreadyExists
                                                                                             : Code::kInternal;
    throw StoreError(c, op_ + ": SQLite " + stage + " failed: " + sqlite3_errmsg(db_));
  }

  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string op_;
};

void exec(sqlite3* db, const char* sql, const std::string& op) {
  char* msg = nullptr;
  const int rc = sqlite3_exec(db, sql, nullptr, nullptr, &msg);
  if (rc != SQLITE_OK) {
    std::string text = msg != nullptr ? msg : sqlite3_errmsg(db);
    sqlite3_free(msg);
    throw StoreError(Code::kInternal, op + ": " + text);
  }
}

/// One transaction: BEGIN IMMEDIATE for writes (takes the write lock up front, so a
/// read-then-write never fails half-way on a lock upgrade), BEGIN for reads (one consistent view).
/// Rolled back unless commit() was reached.
class Txn {
 public:
  Txn(sqlite3* db, bool write, std::string op) : db_(db), op_(std::move(op)) {
    exec(db_, write ? "BEGIN IMMEDIATE" : "BEGIN", op_ + ": begin");
    open_ = true;
  }
  ~Txn() {
    // After some errors (SQLITE_FULL, SQLITE_IOERR) SQLite has rolled back already.
    if (open_ && sqlite3_get_autocommit(db_) == 0) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  Txn(const Txn&) = delete;
  Txn& operator=(const Txn&) = delete;
  void commit() {
    exec(db_, "COMMIT", op_ + ": commit");
    open_ = false;
  }
  const std::string& op() const { return op_; }

 private:
  sqlite3* db_;
  std::string op_;
  bool open_ = false;
};

// ---- JSON columns --------------------------------------------------------------------------------

std::string dump_json(const json& j, const std::string& what) {
  try {
    return j.dump();
  } catch (const json::exception& e) {
    throw std::invalid_argument(what + ": not valid UTF-8 (" + e.what() + ")");
  }
}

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

constexpr const char* kJobColumns =
    "id, state, kind, scene_json, scene_hash, idempotency_key, priority, labels, coalesce(parent_id, ''), "
    "coalesce(sweep_id, ''), particles, seq, created_ms, started_ms, finished_ms, attempts, error, progress_json, "
    "summary_json, checkpoint, snapshots, runs_on_worker, cancel_requested";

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
         "checkpoint, snapshots, runs_on_worker, cancel_requested) "
         "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, 0, 0, 0, ?, ?, ?, ?, ?, ?, 0)",
         op);
  s.bind(1, j.id).bind(2, j.state).bind(3, j.kind).bind(4, j.scene_json).bind(5, j.scene_hash);
  s.bind(6, j.idempotency_key).bind(7, j.priority).bind(8, labels_to_json(j.labels)).bind_ref(9, j.parent_id);
  s.bind_ref(10, j.sweep_id).bind(11, j.particles).bind(12, j.created_ms).bind(13, j.error);
  s.bind(14, j.progress_json).bind(15, j.summary_json).bind(16, j.checkpoint);
  s.bind(17, strings_to_json(j.snapshots, "snapshots")).bind(18, j.runs_on_worker);
  s.run();
  j.seq = sqlite3_last_insert_rowid(db);
  insert_event(db, j.id, "state", kQueued, op);
}

constexpr const char* kSweepColumns =
    "id, name, state, request_json, request_hash, idempotency_key, priority, labels, created_ms, finished_ms, job_ids";

/// A row of kSweepColumns starting at column `o`.
SweepRecord sweep_from_row(const Stmt& s, int o = 0) {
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

/// "SELECT ... FROM jobs WHERE <filter> [AND seq > ?]" with its bound values, in order.
struct Where {
  std::string sql;
  std::vector<std::string> values;
};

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
  for (const auto& [k, v] : f.labels) {
    // Compare as text: json_each yields a JSON string label as its text value.
    w.sql += " AND EXISTS (SELECT 1 FROM json_each(jobs.labels) AS l WHERE l.key = ? AND l.type = 'text' "
             "AND l.value = ?)";
    w.values.push_back(k);
    w.values.push_back(v);
  }
  return w;
}

}  // namespace

// ---- open and migrate ----------------------------------------------------------------------------

Store::Store(const std::filesystem::path& file) : file_(file) {
  const std::string name = file.string();
  const int rc = sqlite3_open_v2(name.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
                                 nullptr);
  if (rc != SQLITE_OK) {
    const std::string msg = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw StoreError(Code::kInternal, "open job store " + name + ": " + msg);
  }
  try {
    const std::string op = "open job store " + name;
    sqlite3_extended_result_codes(db_, 1);
    if (sqlite3_busy_timeout(db_, 5000) != SQLITE_OK) {
      throw StoreError(Code::kInternal, op + ": busy_timeout: " + sqlite3_errmsg(db_));
    }
    {
      Stmt s(db_, "PRAGMA journal_mode = WAL", op + ": journal_mode");
      const std::string mode = s.step() ? s.text(0) : "";
      if (mode != "wal")
        throw StoreError(Code::kInternal, op + ": cannot use WAL journal mode (got \"" + mode + "\")");
    }
    // synchronous = FULL: in WAL mode NORMAL survives a process crash but may lose the last
    // commits on power loss; a job the client was told about (or a result reported done) must not
    // vanish, and an fsync per commit is nothing next to a simulation job.
    exec(db_, "PRAGMA synchronous = FULL", op + ": synchronous");
    exec(db_, "PRAGMA foreign_keys = ON", op + ": foreign_keys");
    {
      Stmt s(db_, "PRAGMA foreign_keys", op + ": foreign_keys");
      if (!s.step() || s.int64(0) != 1) throw StoreError(Code::kInternal, op + ": foreign keys not supported");
    }
    auto check_version = [&](int version) {
      if (version > kSchemaVersion) {
        throw StoreError(Code::kInternal, "job store " + name + " has schema version " + std::to_string(version) +
                                              ", newer than this build's " + std::to_string(kSchemaVersion) +
                                              ": use a newer qdstard");
      }
      if (version < 0) {
        throw StoreError(Code::kInternal,
                         "job store " + name + " has invalid schema version " + std::to_string(version));
      }
    };
    auto read_version = [&] {
      Stmt v(db_, "PRAGMA user_version", op + ": user_version");
      return v.step() ? v.int32(0) : 0;
    };
    // Up to date (the usual case): no write lock needed.
    const int found = read_version();
    check_version(found);
    while (found < kSchemaVersion) {
      Txn t(db_, true, op + ": migrate");
      // Read the version again inside the write transaction: another process may have migrated.
      const int version = read_version();
      check_version(version);
      if (version == kSchemaVersion) break;  // the transaction rolls back: nothing was written
      const int to = version + 1;
      exec(db_, kMigrations[version], op + ": migration to schema version " + std::to_string(to));
      // PRAGMA takes no bound parameters; `to` is this build's own integer.
      exec(db_, ("PRAGMA user_version = " + std::to_string(to)).c_str(), op + ": set user_version");
      t.commit();
    }
  } catch (...) {
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw;
  }
}

Store::~Store() { sqlite3_close_v2(db_); }

int Store::schema_version() { return kSchemaVersion; }

int Store::file_schema_version() {
  std::lock_guard lk(mu_);
  Stmt s(db_, "PRAGMA user_version", "file_schema_version");
  return s.step() ? s.int32(0) : 0;
}

// ---- jobs ----------------------------------------------------------------------------------------

SubmitResult Store::submit_job(JobRecord job, std::int64_t max_queued, bool dedupe) {
  std::lock_guard lk(mu_);
  const std::string op = "submit_job(" + job.id + ")";
  Txn t(db_, true, op);
  if (!job.idempotency_key.empty()) {
    Stmt s(db_, std::string("SELECT ") + kJobColumns + " FROM jobs WHERE idempotency_key = ?", op);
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
    Stmt s(db_,
           std::string("SELECT ") + kJobColumns +
               " FROM jobs WHERE scene_hash = ? AND state NOT IN ('FAILED', 'CANCELLED') ORDER BY seq DESC LIMIT 1",
           op);
    if (s.bind(1, job.scene_hash).step()) {
      JobRecord old = job_from_row(s);
      // The key now names that job (if it had none), so that reusing it for another scene is refused.
      if (!job.idempotency_key.empty() && old.idempotency_key.empty()) {
        Stmt u(db_, "UPDATE jobs SET idempotency_key = ? WHERE id = ?", op);
        u.bind(1, job.idempotency_key).bind(2, old.id).run();
        old.idempotency_key = job.idempotency_key;
        t.commit();
      }
      return {std::move(old), true};
    }
  }
  if (max_queued > 0) {
    Stmt s(db_, "SELECT count(*) FROM jobs WHERE state = 'QUEUED' AND runs_on_worker = 1", op);
    const std::int64_t queued = s.step() ? s.int64(0) : 0;
    if (queued >= max_queued) {
      throw StoreError(Code::kResourceExhausted, "queue full: " + std::to_string(queued) + " jobs queued (limit " +
                                                     std::to_string(max_queued) + ")");
    }
  }
  insert_job(db_, job, op);
  t.commit();
  return {std::move(job), false};
}

std::optional<JobRecord> Store::claim_next() {
  std::lock_guard lk(mu_);
  const std::string op = "claim_next";
  Txn t(db_, true, op);
  Stmt s(db_,
         std::string("SELECT ") + kJobColumns +
             " FROM jobs WHERE state = 'QUEUED' AND runs_on_worker = 1 ORDER BY priority DESC, seq LIMIT 1",
         op);
  if (!s.step()) return std::nullopt;
  JobRecord j = job_from_row(s);
  const std::int64_t now = now_ms();
  if (j.started_ms == 0) j.started_ms = now;
  j.state = kRunning;
  j.attempts += 1;
  Stmt u(db_, "UPDATE jobs SET state = 'RUNNING', started_ms = ?, attempts = ? WHERE id = ?", op);
  u.bind(1, j.started_ms).bind(2, j.attempts).bind(3, j.id).run();
  insert_event(db_, j.id, "state", kRunning, op);
  t.commit();
  return j;
}

std::optional<JobRecord> Store::get_job(const std::string& id) {
  std::lock_guard lk(mu_);
  Txn t(db_, false, "get_job(" + id + ")");
  auto j = load_job(db_, id, t.op());
  t.commit();
  return j;
}

std::vector<JobRecord> Store::list_jobs(const JobFilter& filter, int page_size, const std::string& page_token,
                                        std::string& next_page_token) {
  const std::int64_t after = parse_page_token(page_token);
  const int size = clamp_page_size(page_size);
  const Where w = job_where(filter);
  std::lock_guard lk(mu_);
  Txn t(db_, false, "list_jobs");
  Stmt s(db_, std::string("SELECT ") + kJobColumns + " FROM jobs" + w.sql + " AND seq > ? ORDER BY seq LIMIT ?",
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
  Txn t(db_, false, "count_jobs");
  Stmt s(db_, "SELECT count(*) FROM jobs" + w.sql, t.op());
  int i = 1;
  for (const auto& v : w.values) s.bind(i++, v);
  const std::int64_t n = s.step() ? s.int64(0) : 0;
  t.commit();
  return n;
}

void Store::set_progress(const std::string& id, const std::string& progress_json) {
  std::lock_guard lk(mu_);
  Txn t(db_, true, "set_progress(" + id + ")");
  Stmt s(db_, "UPDATE jobs SET progress_json = ? WHERE id = ?", t.op());
  s.bind(1, progress_json).bind(2, id).run();
  if (sqlite3_changes(db_) == 0) throw StoreError(Code::kNotFound, t.op() + ": no job " + id);
  t.commit();
}

void Store::set_checkpoint(const std::string& id, const std::string& checkpoint) {
  std::lock_guard lk(mu_);
  Txn t(db_, true, "set_checkpoint(" + id + ")");
  Stmt s(db_, "UPDATE jobs SET checkpoint = ? WHERE id = ?", t.op());
  s.bind(1, checkpoint).bind(2, id).run();
  if (sqlite3_changes(db_) == 0) throw StoreError(Code::kNotFound, t.op() + ": no job " + id);
  insert_event(db_, id, "checkpoint", checkpoint, t.op());
  t.commit();
}

void Store::add_snapshot(const std::string& id, const std::string& snapshot) {
  std::lock_guard lk(mu_);
  Txn t(db_, true, "add_snapshot(" + id + ")");
  JobRecord j = require_job(db_, id, t.op());
  j.snapshots.push_back(snapshot);
  Stmt s(db_, "UPDATE jobs SET snapshots = ? WHERE id = ?", t.op());
  s.bind(1, strings_to_json(j.snapshots, "snapshot")).bind(2, id).run();
  t.commit();
}

void Store::add_event(const std::string& id, const std::string& kind, const std::string& message) {
  std::lock_guard lk(mu_);
  Txn t(db_, true, "add_event(" + id + ")");
  {
    Stmt s(db_, "SELECT 1 FROM jobs WHERE id = ?", t.op());
    if (!s.bind(1, id).step()) throw StoreError(Code::kNotFound, t.op() + ": no job " + id);
  }
  insert_event(db_, id, kind, message, t.op());
  t.commit();
}

std::vector<EventRecord> Store::events(const std::string& id) {
  std::lock_guard lk(mu_);
  Txn t(db_, false, "events(" + id + ")");
  {
    Stmt s(db_, "SELECT 1 FROM jobs WHERE id = ?", t.op());
    if (!s.bind(1, id).step()) throw StoreError(Code::kNotFound, t.op() + ": no job " + id);
  }
  Stmt s(db_, "SELECT time_ms, kind, message FROM events WHERE job_id = ? ORDER BY seq", t.op());
  s.bind(1, id);
  std::vector<EventRecord> out;
  while (s.step()) out.push_back({s.int64(0), s.text(1), s.text(2)});
  t.commit();
  return out;
}

void Store::mark_running(const std::string& id) {
  std::lock_guard lk(mu_);
  Txn t(db_, true, "mark_running(" + id + ")");
  const JobRecord j = require_job(db_, id, t.op());
  if (j.state == kRunning) return;  // already: nothing to change
  if (j.state != kQueued)
    throw StoreError(Code::kFailedPrecondition, t.op() + ": job " + id + " is " + j.state + ", not QUEUED");
  Stmt s(db_, "UPDATE jobs SET state = 'RUNNING', started_ms = ? WHERE id = ?", t.op());
  s.bind(1, j.started_ms != 0 ? j.started_ms : now_ms()).bind(2, id).run();
  insert_event(db_, id, "state", kRunning, t.op());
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
  Txn t(db_, true, op);
  const JobRecord j = require_job(db_, id, op);
  if (is_final_state(j.state))
    throw StoreError(Code::kFailedPrecondition, op + ": job " + id + " is already " + j.state);
  Stmt s(db_, "UPDATE jobs SET state = ?, error = ?, summary_json = ?, finished_ms = ? WHERE id = ?", op);
  s.bind(1, state).bind(2, error).bind(3, summary_json).bind(4, now_ms()).bind(5, id).run();
  if (point) {
    const QdstarPoint& q = *point;
    Stmt p(db_,
           "INSERT OR REPLACE INTO qdstar_points (job_id, material, impactor_material, target_radius, speed, "
           "angle_degrees, particles, qdstar, qdstar_uncertainty, q_rd_star, q_rd_star_uncertainty, rho0, status, "
           "runs) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
           op);
    p.bind(1, id).bind(2, q.material).bind(3, q.impactor_material).bind(4, q.target_radius).bind(5, q.speed);
    p.bind(6, q.angle_degrees).bind(7, q.particles).bind(8, q.qdstar).bind(9, q.qdstar_uncertainty);
    p.bind(10, q.q_rd_star).bind(11, q.q_rd_star_uncertainty).bind(12, q.rho0).bind(13, q.status).bind(14, q.runs);
    p.run();
  }
  insert_event(db_, id, "state", error.empty() ? state : state + ": " + error, op);
  t.commit();
}

void Store::requeue(const std::string& id, const std::string& reason) {
  std::lock_guard lk(mu_);
  Txn t(db_, true, "requeue(" + id + ")");
  const JobRecord j = require_job(db_, id, t.op());
  if (j.state != kRunning)
    throw StoreError(Code::kFailedPrecondition, t.op() + ": job " + id + " is " + j.state + ", not RUNNING");
  Stmt s(db_, "UPDATE jobs SET state = 'QUEUED' WHERE id = ?", t.op());
  s.bind(1, id).run();
  insert_event(db_, id, "state", reason.empty() ? std::string(kQueued) : std::string(kQueued) + ": " + reason, t.op());
  t.commit();
}

std::vector<std::string> Store::requeue_all_running(const std::string& reason) {
  std::lock_guard lk(mu_);
  Txn t(db_, true, "requeue_all_running");
  std::vector<std::string> ids;
  {
    Stmt s(db_, "SELECT id FROM jobs WHERE state = 'RUNNING' AND runs_on_worker = 1 ORDER BY seq", t.op());
    while (s.step()) ids.push_back(s.text(0));
  }
  for (const auto& id : ids) {
    Stmt s(db_, "UPDATE jobs SET state = 'QUEUED' WHERE id = ?", t.op());
    s.bind(1, id).run();
    insert_event(db_, id, "restart", reason, t.op());
  }
  t.commit();
  return ids;
}

JobRecord Store::request_cancel(const std::string& id) {
  std::lock_guard lk(mu_);
  Txn t(db_, true, "request_cancel(" + id + ")");
  JobRecord j = require_job(db_, id, t.op());
  if (is_final_state(j.state))
    throw StoreError(Code::kFailedPrecondition, t.op() + ": job " + id + " is already " + j.state);
  if (j.state == kQueued) {
    j.state = kCancelled;
    j.finished_ms = now_ms();
    j.cancel_requested = true;
    Stmt s(db_, "UPDATE jobs SET state = 'CANCELLED', finished_ms = ?, cancel_requested = 1 WHERE id = ?", t.op());
    s.bind(1, j.finished_ms).bind(2, id).run();
    insert_event(db_, id, "state", kCancelled, t.op());
  } else if (!j.cancel_requested) {
    j.cancel_requested = true;
    Stmt s(db_, "UPDATE jobs SET cancel_requested = 1 WHERE id = ?", t.op());
    s.bind(1, id).run();
    insert_event(db_, id, "message", "cancel requested", t.op());
  }
  t.commit();
  return j;
}

bool Store::cancel_requested(const std::string& id) {
  std::lock_guard lk(mu_);
  Txn t(db_, false, "cancel_requested(" + id + ")");
  Stmt s(db_, "SELECT cancel_requested FROM jobs WHERE id = ?", t.op());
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
  Txn t(db_, true, op);
  existing = false;
  if (!sweep.idempotency_key.empty()) {
    Stmt s(db_, std::string("SELECT ") + kSweepColumns + " FROM sweeps WHERE idempotency_key = ?", op);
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
    Stmt dup(db_, "SELECT 1 FROM sweeps WHERE id = ?", op);
    if (dup.bind(1, sweep.id).step())
      throw StoreError(Code::kAlreadyExists, op + ": sweep id " + sweep.id + " already exists");
  }
  sweep.state = kQueued;
  sweep.created_ms = now_ms();
  sweep.finished_ms = 0;
  sweep.job_ids.clear();
  for (const auto& j : jobs) sweep.job_ids.push_back(j.id);
  {
    Stmt s(db_,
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
    insert_job(db_, j, op);
  }
  t.commit();
  return sweep;
}

std::optional<SweepRecord> Store::get_sweep(const std::string& id) {
  std::lock_guard lk(mu_);
  Txn t(db_, false, "get_sweep(" + id + ")");
  auto w = load_sweep(db_, id, t.op());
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
  Txn t(db_, false, "list_sweeps");
  Stmt s(db_, sql, t.op());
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
  Txn t(db_, true, "refresh_sweep(" + id + ")");
  auto w = load_sweep(db_, id, t.op());
  if (!w) throw StoreError(Code::kNotFound, t.op() + ": no sweep " + id);
  std::size_t n = 0, n_final = 0, failed = 0, cancelled = 0, started = 0;
  {
    Stmt s(db_, "SELECT state FROM jobs WHERE id IN (SELECT value FROM json_each(?))", t.op());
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
    Stmt s(db_, "UPDATE sweeps SET state = ?, finished_ms = ? WHERE id = ?", t.op());
    s.bind(1, state).bind(2, finished).bind(3, id).run();
  }
  t.commit();
}

// ---- Q_D* points and health ----------------------------------------------------------------------

std::vector<QdstarPoint> Store::query_points(const std::string& material, double speed, double angle_degrees,
                                             std::int64_t particles, double tolerance) {
  std::lock_guard lk(mu_);
  Txn t(db_, false, "query_points(" + material + ")");
  // Relative tolerance, symmetric: |x - want| <= tolerance * max(|x|, |want|) (0: exact match).
  Stmt s(db_,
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
  Stmt s(db_, "PRAGMA integrity_check", "integrity_check");
  std::string out;
  while (s.step()) {
    if (!out.empty()) out += "\n";
    out += s.text(0);
  }
  return out;
}

}  // namespace qdstar::storage
