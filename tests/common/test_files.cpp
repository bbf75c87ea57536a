// common/files: a file replaced whole or not at all, no temporary left behind.
#include "files/atomic_file.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace qdstar::files {
namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct TempDir {
  TempDir() : path(fs::temp_directory_path() / ("qdstar_files_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  fs::path path;
};

TEST(AtomicFile, ReplacesWholeFile) {
  TempDir dir;
  const auto p = dir.path / "a.txt";
  write_file_atomic(p, "first version, longer");
  write_file_atomic(p, "second");
  EXPECT_EQ(read_text(p), "second");
  EXPECT_FALSE(fs::exists(temporary_path_for(p)));
  EXPECT_EQ(temporary_path_for(p).filename().string().rfind(".a.txt.tmp-", 0), 0u);
  EXPECT_EQ(temporary_path_for(p).parent_path(), p.parent_path());  // same file system: rename is atomic
  EXPECT_THROW(write_file_atomic(dir.path / "no" / "such" / "dir.txt", "x"), std::runtime_error);
}

TEST(AtomicFile, CommitRenamesAndRemovesTheTemporaryOnFailure) {
  TempDir dir;
  const auto p = dir.path / "b.bin";
  const auto tmp = temporary_path_for(p);
  std::ofstream(tmp, std::ios::binary) << std::string("x\0y", 3);
  commit_file(tmp, p);
  EXPECT_EQ(read_text(p), std::string("x\0y", 3));
  EXPECT_FALSE(fs::exists(tmp));

  std::ofstream(tmp) << "z";
  EXPECT_THROW(commit_file(tmp, dir.path / "missing" / "b.bin"), std::runtime_error);
  EXPECT_FALSE(fs::exists(tmp));
  EXPECT_EQ(read_text(p), std::string("x\0y", 3));  // the old file is untouched
}


// A process id that no process has any more: a child that has exited and been reaped.
long dead_pid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return static_cast<long>(pid);
}

TEST(AtomicFile, TemporaryNamesCarryTheirWriter) {
  EXPECT_EQ(temporary_writer(temporary_path_for("/d/checkpoint.h5").filename().string()), static_cast<long>(::getpid()));
  EXPECT_EQ(temporary_writer(".snapshot_0001.hdf5.tmp-123"), 123);
  // The checkpoint writer's names carry a counter after the PID (found by the crash campaign: such
  // files outlived a kill -9).
  EXPECT_EQ(temporary_writer(".checkpoint.h5.tmp-20072-3"), 20072);
  for (const char* other : {"checkpoint.h5", "snapshot_0001.hdf5", "x.tmp-12", ".x.tmp-", ".x.tmp-12a", ".tmp-5", ".",
                            ".x.tmp-12-", ".x.tmp-12-a", ".x.tmp--3"})
    EXPECT_EQ(temporary_writer(other), 0) << other;
}

TEST(AtomicFile, OrphanTemporariesAreRemovedAndLiveOnesKept) {
  // What a kill -9 mid-write leaves: DIR/jobs/ID/.checkpoint.h5.tmp-PID of a process that is gone.
  TempDir dir;
  const fs::path job = dir.path / "jobs" / "job-1";
  fs::create_directories(job);
  const long gone = dead_pid();
  const fs::path orphan_cp = job / (".checkpoint.h5.tmp-" + std::to_string(gone));
  const fs::path orphan_snap = job / (".snapshot_0002.hdf5.tmp-" + std::to_string(gone));
  const fs::path orphan_top = dir.path / (".qdstar.sqlite.tmp-" + std::to_string(gone));
  const fs::path mine = temporary_path_for(job / "summary.json");  // this process: a write in flight
  const fs::path parent = job / (".x.tmp-" + std::to_string(::getppid()));  // alive
  const fs::path keep = job / "checkpoint.h5";
  for (const auto& p : {orphan_cp, orphan_snap, orphan_top, mine, parent, keep}) std::ofstream(p) << "x";
  EXPECT_EQ(remove_orphan_temporaries(dir.path), 3u);
  EXPECT_FALSE(fs::exists(orphan_cp));
  EXPECT_FALSE(fs::exists(orphan_snap));
  EXPECT_FALSE(fs::exists(orphan_top));
  EXPECT_TRUE(fs::exists(mine));
  EXPECT_TRUE(fs::exists(parent));
  EXPECT_TRUE(fs::exists(keep));
  EXPECT_EQ(remove_orphan_temporaries(dir.path / "missing"), 0u);
  // At a server's start nothing of its own is being written: its own PID's files are stale too (a
  // restarted container's server has PID 1 again).
  EXPECT_EQ(remove_orphan_temporaries(dir.path, true), 1u);
  EXPECT_FALSE(fs::exists(mine));
  EXPECT_TRUE(fs::exists(parent));
}

}  // namespace
}  // namespace qdstar::files
