// qdstar server: run one engine scene into an output directory: snapshots (storage::SnapshotWriter),
// progress on stderr, summary.json. Shared by `qdstard run` and `qdstard demo` (and later the job
// workers of the gRPC service).
#pragma once
#include <filesystem>
#include <string>

#include "cli/exit_codes.hpp"
#include "scene/scene.hpp"
#include "sim/run.hpp"

namespace qdstar::server {

// Process exit codes: the table shared with the client (common/cli/exit_codes.hpp, docs/api.md).
// A run that failed numerically (Result.ok == false) exits with kExitJobFailed.
using cli::kExitInterrupted;
using cli::kExitIo;
using cli::kExitJobFailed;
using cli::kExitOk;
using cli::kExitUsage;

struct RunOptions {
  std::filesystem::path out_dir;
  std::string label;            ///< progress prefix
  std::string scene_json;       ///< canonical JSON of the scene, for summary.json and provenance
};

struct RunOutcome {
  sim::Result result;
  std::filesystem::path summary;         ///< empty if it could not be written
  std::filesystem::path final_snapshot;  ///< empty if none was written
  int exit_code = kExitIo;
};

/// Run `scene` (already validated) and write its outputs. Never throws: failures end up in
/// RunOutcome (result.ok = false with the reason, and the matching exit code).
RunOutcome run_scene(const scene::Scene& scene, const RunOptions& options);

/// Install SIGINT/SIGTERM handlers that ask running scenes to stop (a second signal kills).
void install_stop_handlers();
/// True once a stop was requested.
bool stop_requested();

}  // namespace qdstar::server
