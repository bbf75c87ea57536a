// qdstar storage (private to server/storage): rows of the job store's tables as records: the column
// lists, row <-> record mapping (JSON text columns for labels and lists), loads and inserts shared by
// several Store methods, and the filters and page tokens of the list methods.
#pragma once
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "storage/sqlite.hpp"
#include "storage/store.hpp"

namespace qdstar::storage::rows {

std::int64_t now_ms();  ///< Unix time, ms

// ---- JSON columns: invalid UTF-8 throws std::invalid_argument; a malformed column StoreError ------
std::string labels_to_json(const std::map<std::string, std::string>& labels);
std::string strings_to_json(const std::vector<std::string>& v, const std::string& what);
std::map<std::string, std::string> labels_from_json(const std::string& text, const std::string& where);
std::vector<std::string> strings_from_json(const std::string& text, const std::string& where);

// ---- rows ----------------------------------------------------------------------------------------
inline constexpr const char* kJobColumns =
    "id, state, kind, scene_json, scene_hash, idempotency_key, priority, labels, coalesce(parent_id, ''), "
    "coalesce(sweep_id, ''), particles, seq, created_ms, started_ms, finished_ms, attempts, error, progress_json, "
    "summary_json, checkpoint, snapshots, runs_on_worker, cancel_requested, stalled_attempts, owner, executor, "
    "slurm_job_id, slurm_submissions";
inline constexpr const char* kSweepColumns =
    "id, name, state, request_json, request_hash, idempotency_key, priority, labels, created_ms, finished_ms, job_ids, owner";

/// A row of kJobColumns.
JobRecord job_from_row(const sqlite::Stmt& s);
std::optional<JobRecord> load_job(sqlite3* db, const std::string& id, const std::string& op);
/// load_job, or StoreError(kNotFound).
JobRecord require_job(sqlite3* db, const std::string& id, const std::string& op);
void insert_event(sqlite3* db, const std::string& id, const std::string& kind, const std::string& message,
                  const std::string& op);
/// Insert `j` as a new QUEUED job (seq and created_ms assigned) with its "state" event.
void insert_job(sqlite3* db, JobRecord& j, const std::string& op);
/// kResourceExhausted if `owner` has unfinished jobs without a parent such that `adding` more would
/// pass `limit` (0: no limit).
void check_owner_jobs(sqlite3* db, const std::string& owner, std::int64_t adding, std::int64_t limit,
                      const std::string& op);
/// A row of kSweepColumns starting at column `o`.
SweepRecord sweep_from_row(const sqlite::Stmt& s, int o = 0);
std::optional<SweepRecord> load_sweep(sqlite3* db, const std::string& id, const std::string& op);

// ---- filters and pages ---------------------------------------------------------------------------
/// seq after which a page starts: 0 for "", else the decimal text the previous page returned.
std::int64_t parse_page_token(const std::string& token);
int clamp_page_size(int page_size);
/// std::invalid_argument naming `what` for a state that is not one of the five.
void check_states(const std::vector<std::string>& states, const char* what);

/// "SELECT ... FROM jobs WHERE <filter> [AND seq > ?]" with its bound values, in order.
struct Where {
  std::string sql;
  std::vector<std::string> values;
};
Where job_where(const JobFilter& f);

}  // namespace qdstar::storage::rows
