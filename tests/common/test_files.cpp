// common/files: a file replaced whole or not at all, no temporary left behind.
#include "files/atomic_file.hpp"

#include <gtest/gtest.h>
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

}  // namespace
}  // namespace qdstar::files
