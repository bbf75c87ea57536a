// qdstar server: where a running job's reports go (progress, snapshots written, events, the latest
// checkpoint). A job on this server's workers reports to the store and the hub (StoreSink); a job
// run elsewhere, by `qdstard work` on a cluster node that never opens the store (issue 15), reports
// to files in its job folder (JournalSink), which the server reads back (JournalReader) and applies
// to a StoreSink. Durable records (snapshots, checkpoints, events) are lines of journal.jsonl, each
// fsynced; progress, of which only the latest matters, is progress.json, replaced as it changes.
#pragma once
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "qdstar/v1/service.pb.h"

namespace qdstar::storage {
class Store;
}

namespace qdstar::server {

class Hub;

class JobSink {
 public:
  virtual ~JobSink() = default;
  /// The job's progress now. `store_it`: also worth keeping (the observer says so every 5 s).
  virtual void progress(const v1::Progress& p, bool store_it) = 0;
  /// A snapshot written: its path relative to the data directory, its size [bytes] and SHA-256.
  virtual void snapshot(const std::string& path, std::int64_t size, const std::string& sha256) = 0;
  /// A message for the job's events (a checkpoint skipped for the disk, say).
  virtual void event(const std::string& message) = 0;
  /// The job's checkpoint, written whole: its path relative to the data directory.
  virtual void checkpoint(const std::string& path) = 0;
};

/// Reports of job `id` to the store and the hub. A search's trial (`parent_id` set) shows on the
/// search too: trials done plus this one's fraction, over the four window runs a search needs at
/// least. Progress and events never throw (a full store loses them, not the run); snapshot and
/// checkpoint records throw storage::StoreError.
class StoreSink final : public JobSink {
 public:
  StoreSink(storage::Store& store, Hub& hub, std::string id, std::string parent_id, int trials_done)
      : store_(store), hub_(hub), id_(std::move(id)), parent_id_(std::move(parent_id)), trials_done_(trials_done) {}
  void progress(const v1::Progress& p, bool store_it) override;
  void snapshot(const std::string& path, std::int64_t size, const std::string& sha256) override;
  void event(const std::string& message) override;
  void checkpoint(const std::string& path) override;

 private:
  storage::Store& store_;
  Hub& hub_;
  std::string id_, parent_id_;
  int trials_done_;
};

/// Reports to files in the job folder `dir`: journal.jsonl (one JSON object a line, appended and
/// fsynced: {"kind": "snapshot", "path", "size", "sha256"}, {"kind": "checkpoint", "path"},
/// {"kind": "event", "message"}) and progress.json (the latest Progress in the proto JSON mapping,
/// renamed into place; not fsynced, a lost one costs nothing). Throws std::runtime_error naming the
/// file when a durable record cannot be written.
class JournalSink final : public JobSink {
 public:
  explicit JournalSink(std::filesystem::path dir) : dir_(std::move(dir)) {}
  void progress(const v1::Progress& p, bool store_it) override;
  void snapshot(const std::string& path, std::int64_t size, const std::string& sha256) override;
  void event(const std::string& message) override;
  void checkpoint(const std::string& path) override;

 private:
  void append(const std::string& line);
  std::filesystem::path dir_;
};

/// Follows the journal.jsonl and progress.json of job folder `dir` from where it last read.
class JournalReader {
 public:
  explicit JournalReader(std::filesystem::path dir, std::int64_t offset = 0) : dir_(std::move(dir)), offset_(offset) {}
  /// Applies the records appended since the last call to `to` (complete lines only: a line being
  /// written is taken at the next call), then the progress if it changed (worth storing at the first
  /// change and then every 5 s). A line that is not a record is skipped and counted (damaged()).
  /// Returns the number of records applied.
  int apply_new(JobSink& to);
  std::int64_t offset() const { return offset_; }  ///< bytes of the journal read so far
  int damaged() const { return damaged_; }

 private:
  std::filesystem::path dir_;
  std::int64_t offset_ = 0;
  int damaged_ = 0;
  std::string progress_seen_;
  std::chrono::steady_clock::time_point stored_at_{};  ///< when progress was last passed on to be stored
};

}  // namespace qdstar::server
