// qdstar storage: the job store's schema migrations (see migrations.hpp).
#include "storage/migrations.hpp"

#include <iterator>

#include "storage/sqlite.hpp"

namespace qdstar::storage::migrations {
namespace {

using Code = StoreError::Code;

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
    // 3: claims of a job since its last checkpoint (attempts counts every claim): a job that keeps
    // making progress across restarts is never given up on; the recorded size and checksum of each
    // snapshot file.
    R"sql(
ALTER TABLE jobs ADD COLUMN stalled_attempts INTEGER NOT NULL DEFAULT 0;
-- Each snapshot file's size and SHA-256 when it was written: FetchSnapshot serves only a file that
-- still has them (not a truncated or altered one).
CREATE TABLE snapshot_files (
  job_id  TEXT    NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
  path    TEXT    NOT NULL,                           -- relative to the data directory
  size    INTEGER NOT NULL,                           -- bytes
  sha256  TEXT    NOT NULL,                           -- hex
  PRIMARY KEY (job_id, path)
);
)sql",
    // 4: users and ownership. A user holds a bearer token, of which only the SHA-256 is kept; every
    // job and sweep has an owner (the user who submitted it; '' = submitted while the store had no
    // users). Idempotency keys are per owner: one user's key neither finds nor blocks another's.
    R"sql(
CREATE TABLE users (
  name       TEXT    PRIMARY KEY,
  token_hash TEXT    NOT NULL UNIQUE,                 -- SHA-256 hex of the token (the token is not stored)
  admin      INTEGER NOT NULL DEFAULT 0 CHECK (admin IN (0, 1)),
  created_ms INTEGER NOT NULL,                        -- Unix time, ms
  revoked_ms INTEGER NOT NULL DEFAULT 0               -- Unix time, ms; 0 = the token is valid
);
ALTER TABLE jobs ADD COLUMN owner TEXT NOT NULL DEFAULT '';
ALTER TABLE sweeps ADD COLUMN owner TEXT NOT NULL DEFAULT '';
DROP INDEX jobs_idempotency;
CREATE UNIQUE INDEX jobs_idempotency ON jobs(owner, idempotency_key) WHERE idempotency_key <> '';
DROP INDEX sweeps_idempotency;
CREATE UNIQUE INDEX sweeps_idempotency ON sweeps(owner, idempotency_key) WHERE idempotency_key <> '';
CREATE INDEX jobs_owner ON jobs(owner, seq);
CREATE INDEX sweeps_owner ON sweeps(owner, seq);
)sql",
    // 4 -> 5: where a job runs (issue 15): the executor of its latest attempt, and on Slurm the
    // batch job id of the latest submission and how many submissions it took.
    R"sql(
ALTER TABLE jobs ADD COLUMN executor TEXT NOT NULL DEFAULT 'local';  -- 'local' or 'slurm'
ALTER TABLE jobs ADD COLUMN slurm_job_id TEXT NOT NULL DEFAULT '';   -- '' = never submitted to Slurm
ALTER TABLE jobs ADD COLUMN slurm_submissions INTEGER NOT NULL DEFAULT 0;
)sql",
};

constexpr int kSchemaVersion = static_cast<int>(std::size(kMigrations));

}  // namespace

int latest_version() { return kSchemaVersion; }

int file_version(sqlite3* db, const std::string& op) {
  sqlite::Stmt v(db, "PRAGMA user_version", op);
  return v.step() ? v.int32(0) : 0;
}

void upgrade(sqlite3* db, const std::string& name) {
  const std::string op = "open job store " + name;
  auto check_version = [&](int version) {
    if (version > kSchemaVersion) {
      throw StoreError(Code::kInternal, "job store " + name + " has schema version " + std::to_string(version) +
                                            ", newer than this build's " + std::to_string(kSchemaVersion) +
                                            ": use a newer qdstard");
    }
    if (version < 0) {
      throw StoreError(Code::kInternal, "job store " + name + " has invalid schema version " + std::to_string(version));
    }
  };
  // Up to date (the usual case): no write lock needed.
  const int found = file_version(db, op + ": user_version");
  check_version(found);
  while (found < kSchemaVersion) {
    sqlite::Txn t(db, true, op + ": migrate");
    // Read the version again inside the write transaction: another process may have migrated.
    const int version = file_version(db, op + ": user_version");
    check_version(version);
    if (version == kSchemaVersion) break;  // the transaction rolls back: nothing was written
    const int to = version + 1;
    sqlite::exec(db, kMigrations[version], op + ": migration to schema version " + std::to_string(to));
    // PRAGMA takes no bound parameters; `to` is this build's own integer.
    sqlite::exec(db, ("PRAGMA user_version = " + std::to_string(to)).c_str(), op + ": set user_version");
    t.commit();
  }
}

}  // namespace qdstar::storage::migrations
