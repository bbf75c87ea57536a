// qdstar server: the observer of a running job. Snapshots go to the job's directory, checkpoints
// every checkpoint_seconds (or when asked to stop), and what was written, and the progress (every
// 200 ms, worth storing every 5 s), to a JobSink (sink.hpp: the store and the hub on this server's
// workers, files in the job folder elsewhere); it stops the run on a cancel or a drain, and on a
// snapshot it cannot write. Before each
// write it checks the disk for the size of the last one and a margin: a full disk gives the reason
// "no space left on device (DIR: N KiB free ...)" instead of the writing library's error, and no
// half-written file.
#pragma once
#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "qdstar/v1/service.pb.h"
#include "sim/run.hpp"
#include "sink.hpp"
#include "storage/snapshot_writer.hpp"

namespace qdstar::server {

/// What the observer of a job needs to know of it.
struct ObservedJob {
  std::string id;                  ///< job id, recorded in its checkpoints
  std::string scene_json;          ///< the stored scene: provenance of the files written
  std::filesystem::path data;      ///< the data directory: records name files relative to it
  std::filesystem::path dir;       ///< the job's folder
  double checkpoint_seconds = 60;  ///< wall time between checkpoints, s
};

/// The observer of one job attempt.
class JobObserver final : public sim::Observer {
 public:
  using Clock = std::chrono::steady_clock;
  /// `first_snapshot`: the snapshots already written (a resumed run numbers on after them).
  JobObserver(JobSink& sink, ObservedJob job, std::function<bool()> stop, std::size_t first_snapshot);

  void on_progress(const sim::Progress& p) override;
  void on_snapshot(const sim::Snapshot& s) override;
  bool want_checkpoint() override;
  void on_checkpoint(const sim::Checkpoint& cp) override;
  bool should_stop() override { return error_.has_value() || stop_(); }

  const std::optional<std::string>& error() const { return error_; }
  const v1::Progress& progress() const { return progress_; }
  std::string last_snapshot() const {
    return writer_.files().empty() ? "" : writer_.files().back().filename().string();
  }

 private:
  JobSink& sink_;
  ObservedJob job_;
  std::filesystem::path dir_;
  std::function<bool()> stop_;
  std::string phase_;
  double phase_t0_ = 0;  ///< simulated time at which the current phase began, s
  storage::SnapshotWriter writer_;
  v1::Progress progress_;
  std::vector<double> early_dt_;
  double dt_median_ = 0;  ///< median dt of the first 20 steps, s
  std::optional<std::string> error_;
  Clock::time_point last_cp_, last_store_, last_pub_{};
  int checkpoints_ = 0;
  std::int64_t snapshot_bytes_ = 0, checkpoint_bytes_ = 0;  ///< sizes of the last ones written, bytes
};

}  // namespace qdstar::server
