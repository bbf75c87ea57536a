// qdstar server: one attempt at a job, wherever it runs: read the job's checkpoint (if it is this
// job's and usable), run the scene with a JobObserver reporting to a JobSink, and say how it ended,
// with the summary. The worker threads of `qdstard serve` (scheduler.cpp, StoreSink) and
// `qdstard work` on a cluster node (work.cpp, JournalSink) both run jobs through it.
#pragma once
#include <filesystem>
#include <functional>
#include <string>

#include "qdstar/v1/service.pb.h"
#include "sim/run.hpp"
#include "sink.hpp"

namespace qdstar::server {

struct AttemptInput {
  std::string id;                  ///< job id
  std::string scene_json;          ///< the stored (canonical) scene
  std::string checkpoint;          ///< the job's checkpoint, relative to `data` ("" = none)
  std::filesystem::path data;      ///< the data directory
  int threads = 1;                 ///< OpenMP threads
  double checkpoint_seconds = 60;  ///< wall time between checkpoints, s
};

struct AttemptOutcome {
  bool ran = false;       ///< the engine ran (false: the scene or the checkpoint could not be read)
  bool stopped = false;   ///< stop() ended it before its end (a cancel or a drain): no result
  std::string state;      ///< storage::kCompleted or kFailed (when not stopped)
  std::string error;      ///< why it failed
  std::string summary;    ///< the summary JSON (stored with the job; also summary.json) when it ran
  bool observed = false;  ///< the scene was read and an observer ran (progress below is its last)
  v1::Progress progress;  ///< the last progress
  double wall_seconds = -1;            ///< the run's wall time, s (-1: did not run)
  std::int64_t particle_updates = 0;   ///< particles x steps
};

/// Runs one attempt of job `in` in DATA/jobs/ID with `sink` and `bodies`. `stop` is polled every
/// step (true: checkpoint and stop). Never throws for the job's own trouble (a bad scene, a failed
/// run, a full disk): the outcome says so.
AttemptOutcome run_attempt(const AttemptInput& in, JobSink& sink, sim::BodyCache& bodies, const std::function<bool()>& stop);

}  // namespace qdstar::server
