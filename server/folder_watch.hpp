// qdstar server: which batch jobs' folders changed (the Slurm executor, issue 15), so that the
// server reads a job's files when the worker writes them, not on a timer. inotify(7) on the folders;
// it sees writes made on this machine only, so on a network file system (NFS, Lustre, GPFS, ...),
// where the workers write from other nodes, the caller keeps polling (on_network_fs says which).
#pragma once
#include <chrono>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace qdstar::server {

/// The type of file system `path` is on when it is a network or cluster one ("nfs", "lustre", ...),
/// else empty (a local one, or unknown: statfs failed).
std::string network_fs_name(const std::filesystem::path& path);

class FolderWatch {
 public:
  FolderWatch();
  ~FolderWatch();
  FolderWatch(const FolderWatch&) = delete;
  FolderWatch& operator=(const FolderWatch&) = delete;
  /// False where inotify is not available (no instance left): wait() then only sleeps.
  bool ok() const { return fd_ >= 0; }
  /// Follow folder `dir` under the name `id` (a file written whole or renamed into it, one created
  /// or removed). False when it cannot be watched. Thread-safe, as are the others.
  bool add(const std::string& id, const std::filesystem::path& dir);
  void remove(const std::string& id);
  struct Changes {
    std::vector<std::string> ids;  ///< the folders written since the last wait, each once
    bool all = false;              ///< events were lost (the queue overflowed): look at every folder
  };
  /// Waits up to `timeout` for a change, then returns what changed (empty on a timeout).
  Changes wait(std::chrono::milliseconds timeout);

 private:
  int fd_ = -1;
  std::mutex mu_;
  std::map<int, std::string> ids_;  ///< watch descriptor -> id
};

}  // namespace qdstar::server
