// qdstar server: Slurm through its own commands (sbatch, scontrol, scancel on PATH, with the server's
// environment: SLURM_CONF and the like). The executor that uses it is in slurm.cpp (JobManager's
// dispatch_slurm and slurm_loop); docs/architecture.md maps the states.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace qdstar::server {

/// Runs `argv` (looked up on PATH) without a shell; its standard output and error into `output`
/// (the first 64 KiB). Returns its exit status (127: it could not be started).
int run_command(const std::vector<std::string>& argv, std::string& output);

/// A batch job as scontrol shows it.
struct SlurmJobState {
  bool known = false;     ///< false: Slurm does not know the id (never, or purged after MinJobAge)
  std::string state;      ///< JobState: PENDING, RUNNING, COMPLETING, COMPLETED, FAILED, CANCELLED, TIMEOUT, NODE_FAIL, PREEMPTED, ...
  std::string reason;     ///< Reason
  std::string exit_code;  ///< ExitCode, "status:signal"
};

/// Whether a batch job in `state` may still run (it is waiting, starting, running or ending).
bool slurm_active(const std::string& state);

class SlurmClient {
 public:
  /// sbatch --parsable ARGS SCRIPT; the batch job id. Throws std::runtime_error with sbatch's words.
  std::string submit(const std::vector<std::string>& args, const std::filesystem::path& script);
  SlurmJobState state(const std::string& id);
  /// scancel ID (Slurm sends SIGTERM, then SIGKILL after its KillWait). False if scancel failed.
  bool cancel(const std::string& id);
};

}  // namespace qdstar::server
