// qdstar server: the observer of a job on a worker. Progress goes to the hub (and the store every
// 5 s), snapshots to the job's directory, checkpoints every checkpoint_seconds (or when asked to
// stop); it stops the run on a cancel or a drain, and on a snapshot it cannot write. Before each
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

#include "jobs.hpp"
#include "sim/run.hpp"
#include "storage/snapshot_writer.hpp"

namespace qdstar::server {

/// The observer of one job attempt.
class JobObserver final : public sim::Observer {
 public:
  using Clock = std::chrono::steady_clock;
  /// `trials_done`: for a search's trial, the search's finished trials (its progress is shown on
  /// the search too).
  JobObserver(JobManager& m, const storage::JobRecord& job, std::filesystem::path dir,
              std::function<bool()> stop, std::size_t first_snapshot, int trials_done);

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
  JobManager& m_;
  const storage::JobRecord& job_;
  std::filesystem::path dir_;
  std::function<bool()> stop_;
  int trials_done_ = 0;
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
