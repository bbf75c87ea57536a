// qdstar storage: the durable job store, one SQLite database (DATA/qdstar.sqlite, WAL mode,
// versioned schema migrations in PRAGMA user_version). Holds sweeps, jobs (state, scene, progress,
// checkpoint file, result), their events and the Q_D* points. No protobuf or gRPC here: records are
// plain structs with JSON text for the nested parts; server/ maps them to proto messages.
//
// Layers: storage/sqlite.hpp (the C API wrapper), storage/migrations.hpp (the schema), store.cpp
// (this repository).
//
// Thread-safe: one connection guarded by a mutex (every method is one transaction). A method
// either commits all of its writes or none (a crash mid-call leaves the previous state).
#pragma once
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "storage/store_error.hpp"

namespace qdstar::storage {

namespace sqlite {
class Connection;
}

/// Job and sweep states, stored as these names.
inline constexpr const char* kQueued = "QUEUED";
inline constexpr const char* kRunning = "RUNNING";
inline constexpr const char* kCompleted = "COMPLETED";
inline constexpr const char* kFailed = "FAILED";
inline constexpr const char* kCancelled = "CANCELLED";
bool is_final_state(const std::string& state);

struct JobRecord {
  std::string id;                  ///< "job-" + 16 hex digits (assigned by the caller)
  std::string state = kQueued;
  std::string kind;                ///< "collision", "qdstar", "shock_tube", ...
  std::string scene_json;          ///< canonical JSON of the scene
  std::string scene_hash;          ///< SHA-256 hex of scene_json
  std::string idempotency_key;     ///< may be empty
  int priority = 0;
  std::map<std::string, std::string> labels;
  std::string parent_id;           ///< a search trial: its search job
  std::string sweep_id;
  std::int64_t particles = 0;
  std::int64_t seq = 0;            ///< insertion order (FIFO), assigned by the store
  std::int64_t created_ms = 0;     ///< Unix time, ms (store assigns on insert)
  std::int64_t started_ms = 0;     ///< 0 = not yet
  std::int64_t finished_ms = 0;
  int attempts = 0;                ///< times claimed by a worker
  int stalled_attempts = 0;        ///< claims since the last checkpoint (this one included)
  std::string error;
  std::string progress_json;       ///< latest progress (JSON object), "" = none
  std::string summary_json;        ///< the run's summary.json once finished, "" = none
  std::string checkpoint;          ///< latest checkpoint file, relative to the data directory
  std::vector<std::string> snapshots;  ///< snapshot files, relative to the data directory
  bool runs_on_worker = true;      ///< false for search jobs (scheduled by the server, not run)
  bool cancel_requested = false;   ///< a cancel was asked for (read only: set by request_cancel)
  std::string owner;               ///< the user who submitted it (a trial: its search's); "" = none
  std::string executor = "local";  ///< where its latest attempt ran: "local" (a worker thread) or "slurm"
  std::string slurm_job_id;        ///< Slurm: the batch job of the latest submission ("" = none)
  int slurm_submissions = 0;       ///< Slurm: batch jobs submitted for it so far
};

struct EventRecord {
  std::int64_t time_ms = 0;
  std::string kind;                ///< "state", "message", "checkpoint", "restart"
  std::string message;
};

struct SweepRecord {
  std::string id;                  ///< "sweep-" + 16 hex digits
  std::string name;
  std::string state = kQueued;
  std::string request_json;        ///< the canonical request, for provenance and key reuse checks
  std::string request_hash;
  std::string idempotency_key;
  int priority = 0;
  std::map<std::string, std::string> labels;
  std::int64_t created_ms = 0;
  std::int64_t finished_ms = 0;
  std::vector<std::string> job_ids;  ///< its search jobs, in point order
  std::string owner;               ///< the user who submitted it; "" = none
};

/// One Q_D* estimate, written when a search job completes.
struct QdstarPoint {
  std::string job_id;
  std::string material;
  std::string impactor_material;
  double target_radius = 0;        ///< m
  double speed = 0;                ///< m/s
  double angle_degrees = 0;
  std::int64_t particles = 0;      ///< target resolution
  double qdstar = 0, qdstar_uncertainty = 0;        ///< J/kg
  double q_rd_star = 0, q_rd_star_uncertainty = 0;  ///< J/kg
  double rho0 = 0;                 ///< target reference density, kg/m^3
  std::string status;              ///< "converged", "resolution-limited"
  int runs = 0;
};

struct JobFilter {
  std::vector<std::string> states;            ///< empty = any
  std::string kind, sweep_id, parent_id;      ///< empty = any
  std::map<std::string, std::string> labels;  ///< all must match
  std::optional<std::string> owner;           ///< nullopt = any owner
};

/// A user of the service: a name and a bearer token, of which the store keeps only the SHA-256.
struct UserRecord {
  std::string name;
  bool admin = false;              ///< sees and cancels every user's jobs
  std::int64_t created_ms = 0;     ///< Unix time, ms (of the current token)
  std::int64_t revoked_ms = 0;     ///< Unix time, ms; 0 = the token is valid
};

/// What submit_job and submit_sweep refuse with kResourceExhausted (0 = no limit).
struct SubmitLimits {
  std::int64_t max_queued = 0;      ///< QUEUED jobs that run on workers, in all
  std::int64_t max_owner_jobs = 0;  ///< unfinished (QUEUED or RUNNING) jobs of the owner that have no
                                    ///< parent: a search counts once, not each of its trials
};

struct SubmitResult {
  JobRecord job;
  bool existing = false;           ///< an identical scene or the same key was found
};

class Store {
 public:
  /// Open (creating) the database, check it (PRAGMA quick_check) and migrate its schema to the
  /// latest version. Throws StoreError(kInternal) naming the file on failure: a file that is not a
  /// database or fails the check (with the check's first findings), or whose schema is newer than
  /// this build knows. Nothing is written to a file that fails.
  explicit Store(const std::filesystem::path& file);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  /// Page sizes of list_jobs and list_sweeps: page_size <= 0 means the default; larger than the
  /// maximum means the maximum. A malformed page_token throws std::invalid_argument("page_token: ...").
  static constexpr int kDefaultPageSize = 100;
  static constexpr int kMaxPageSize = 1000;

  static int schema_version();     ///< latest version this build writes
  int file_schema_version();       ///< PRAGMA user_version of the open file

  /// Insert a job, or find the one it duplicates among the jobs of the same owner, in one transaction:
  ///  - a non-empty idempotency key already used: the same scene_hash returns that job
  ///    (existing = true), another hash throws kAlreadyExists;
  ///  - else a job with the same scene_hash that is not FAILED or CANCELLED: returned (existing);
  ///    (dedupe = false skips this check, for trials that must run again);
  ///  - else, past a limit (SubmitLimits: the queue, the owner's unfinished jobs; a trial, which has a
  ///    parent, counts against neither): kResourceExhausted naming the limit;
  ///  - else insert (seq, created_ms assigned) with a "state" event "QUEUED".
  SubmitResult submit_job(JobRecord job, const SubmitLimits& limits, bool dedupe = true);
  SubmitResult submit_job(JobRecord job, std::int64_t max_queued, bool dedupe = true) {
    return submit_job(std::move(job), SubmitLimits{max_queued, 0}, dedupe);
  }

  /// The next QUEUED job that runs on a worker: highest priority, then lowest seq, among the owners
  /// with fewer than max_running_per_owner RUNNING worker jobs (0: any owner). Marks it RUNNING
  /// (started_ms if 0, attempts + 1, stalled_attempts + 1) with a "state" event. nullopt if none.
  std::optional<JobRecord> claim_next(int max_running_per_owner = 0);

  std::optional<JobRecord> get_job(const std::string& id);
  /// Jobs matching `filter`, ordered by seq; `page_token` is opaque ("" = from the start).
  std::vector<JobRecord> list_jobs(const JobFilter& filter, int page_size, const std::string& page_token,
                                   std::string& next_page_token);
  std::int64_t count_jobs(const JobFilter& filter);
  /// Jobs by state and by whether they run on a worker (one query, for the metrics).
  struct JobCount {
    std::string state;
    bool on_worker = true;
    std::int64_t count = 0;
  };
  std::vector<JobCount> job_counts();

  /// Latest progress of a running job (no event).
  void set_progress(const std::string& id, const std::string& progress_json);
  /// Record a checkpoint file (replacing the previous one) with a "checkpoint" event; the job has
  /// made progress, so its stalled_attempts restart from 0.
  void set_checkpoint(const std::string& id, const std::string& checkpoint);
  /// Append a snapshot file (relative to the data directory) with its size (bytes) and SHA-256
  /// (hex) as written; size < 0 records none (the file is listed, not checked).
  void add_snapshot(const std::string& id, const std::string& snapshot, std::int64_t size = -1,
                    const std::string& sha256 = "");
  /// The recorded size and SHA-256 of a snapshot file; nullopt where none was recorded (files of
  /// versions before the record).
  std::optional<std::pair<std::int64_t, std::string>> snapshot_record(const std::string& id, const std::string& snapshot);
  void add_event(const std::string& id, const std::string& kind, const std::string& message);
  std::vector<EventRecord> events(const std::string& id);
  /// State change of a search job (not on a worker) to RUNNING.
  void mark_running(const std::string& id);

  /// Finish a RUNNING (or QUEUED) job: state COMPLETED/FAILED/CANCELLED, error, summary, and (for
  /// a completed search) its Q_D* point, all in one transaction with a "state" event. A job already
  /// final throws kFailedPrecondition.
  void finish_job(const std::string& id, const std::string& state, const std::string& error,
                  const std::string& summary_json, const std::optional<QdstarPoint>& point = std::nullopt);
  /// Put a RUNNING job back in the queue (SIGTERM drain), keeping its checkpoint, with an event.
  void requeue(const std::string& id, const std::string& reason);
  /// At start-up: every RUNNING job that runs on a worker back to QUEUED (keeping its checkpoint),
  /// with a "restart" event. Returns their ids. Jobs handed to Slurm (executor "slurm" with a
  /// batch job) stay RUNNING: their batch jobs run on without the server, which re-attaches to them.
  std::vector<std::string> requeue_all_running(const std::string& reason);
  /// A RUNNING job handed to Slurm as batch job `slurm_job_id`: executor "slurm", the id, one more
  /// submission, and an event.
  void set_slurm_submission(const std::string& id, const std::string& slurm_job_id);

  /// Cancel: QUEUED -> CANCELLED now (returns the job). A RUNNING job is returned unchanged with
  /// cancel_requested set; the worker finishes it as CANCELLED. Final states: kFailedPrecondition.
  /// Unknown id: kNotFound.
  JobRecord request_cancel(const std::string& id);
  bool cancel_requested(const std::string& id);

  /// Insert a sweep and its search jobs in one transaction (idempotency as submit_job, by
  /// request_hash, among the sweeps of the same owner). The jobs get sweep_id and the sweep's owner.
  /// A new sweep whose jobs would take its owner past max_owner_jobs unfinished jobs (SubmitLimits;
  /// 0 = no limit): kResourceExhausted.
  SweepRecord submit_sweep(SweepRecord sweep, std::vector<JobRecord> jobs, bool& existing,
                           std::int64_t max_owner_jobs = 0);
  std::optional<SweepRecord> get_sweep(const std::string& id);
  /// Sweeps in these states (empty = any) of `owner` (nullopt = any), ordered by insertion.
  std::vector<SweepRecord> list_sweeps(const std::vector<std::string>& states, int page_size,
                                       const std::string& page_token, std::string& next_page_token,
                                       const std::optional<std::string>& owner = std::nullopt);
  /// Recompute a sweep's state from its jobs (RUNNING once one started; final once all are).
  void refresh_sweep(const std::string& id);

  /// Stored Q_D* points for a material, speed and angle (relative tolerance), optionally one
  /// resolution (particles = 0: all) and the searches of one owner (nullopt: any), sorted by radius
  /// then particles.
  std::vector<QdstarPoint> query_points(const std::string& material, double speed, double angle_degrees,
                                        std::int64_t particles, double tolerance,
                                        const std::optional<std::string>& owner = std::nullopt);

  // ---- users (store_users.cpp) ----
  /// Add `name` with the SHA-256 (hex) of its new token, or give a revoked user a new token (their
  /// jobs stay theirs). An active user of that name: kAlreadyExists. The caller checks the name.
  void add_user(const std::string& name, const std::string& token_hash, bool admin);
  /// The token of `name` stops working now (the next call with it is refused). Unknown or already
  /// revoked: kNotFound / kFailedPrecondition.
  void revoke_user(const std::string& name);
  std::vector<UserRecord> list_users();
  /// The active user whose token has this SHA-256 (hex), or nullopt.
  std::optional<UserRecord> user_by_token_hash(const std::string& token_hash);
  /// Whether any user was ever added (revoked ones count): then every call needs a token.
  bool has_users();

  /// PRAGMA integrity_check: "ok" when healthy.
  std::string integrity_check();

 private:
  std::mutex mu_;
  std::unique_ptr<sqlite::Connection> db_;
  std::filesystem::path file_;
};

}  // namespace qdstar::storage
