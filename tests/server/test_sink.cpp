// Tests for server/sink.cpp: a job's reports through files (JournalSink, read back by JournalReader)
// arrive as they would have directly: the same records in the same order, nothing twice, nothing
// lost to a line still being written or to a store that refused a record. This is the path of a job
// run away from the store (issue 15).
#include "folder_watch.hpp"
#include "observer.hpp"
#include "records.hpp"
#include "sink.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "convert.hpp"
#include "sim/run.hpp"
#include "storage/sha256.hpp"

namespace qdstar::server {
namespace {

namespace fs = std::filesystem;

/// Every report as a line of text, in order; `refuse` makes the next snapshot record throw once.
class Recorder final : public JobSink {
 public:
  void progress(const v1::Progress& p, bool store_it) override {
    ++progress_calls;
    if (store_it) progress_lines.push_back(progress_to_json(p));
  }
  void snapshot(const std::string& path, std::int64_t size, const std::string& sha256) override {
    if (refuse) {
      refuse = false;
      throw std::runtime_error("store full");
    }
    lines.push_back("snapshot " + path + " " + std::to_string(size) + " " + sha256);
  }
  void event(const std::string& message) override { lines.push_back("event " + message); }
  void checkpoint(const std::string& path) override { lines.push_back("checkpoint " + path); }
  std::vector<std::string> lines, progress_lines;  ///< progress_lines: the progress worth storing
  int progress_calls = 0;
  bool refuse = false;
};

class SinkTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("qdstar_sink_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(SinkTest, JournalRecordsArriveOnceInOrder) {
  JournalSink out(dir_);
  Recorder in;
  JournalReader reader(dir_);
  EXPECT_EQ(reader.apply_new(in), 0);  // nothing written yet: no file, no error
  out.snapshot("jobs/j/snapshot_000.hdf5", 1234, "ab12");
  out.event("checkpoint not written: no space left on device");
  EXPECT_EQ(reader.apply_new(in), 2);
  out.checkpoint("jobs/j/checkpoint.h5");
  EXPECT_EQ(reader.apply_new(in), 1);
  EXPECT_EQ(reader.apply_new(in), 0);  // nothing new: nothing twice
  EXPECT_EQ(in.lines, (std::vector<std::string>{"snapshot jobs/j/snapshot_000.hdf5 1234 ab12",
                                                "event checkpoint not written: no space left on device",
                                                "checkpoint jobs/j/checkpoint.h5"}));
  // A reader started at a stored offset (a restarted server) takes up where the last one stopped.
  out.event("later");
  Recorder again;
  JournalReader resumed(dir_, reader.offset());
  EXPECT_EQ(resumed.apply_new(again), 1);
  EXPECT_EQ(again.lines, std::vector<std::string>{"event later"});
}

TEST_F(SinkTest, ALineBeingWrittenWaitsAndADamagedOneIsSkipped) {
  Recorder in;
  JournalReader reader(dir_);
  {
    std::ofstream f(dir_ / "journal.jsonl", std::ios::binary | std::ios::app);
    f << R"({"kind": "event", "message": "whole"})" << "\n" << R"({"kind": "checkpoint", "pa)";
  }
  EXPECT_EQ(reader.apply_new(in), 1);
  EXPECT_EQ(in.lines, std::vector<std::string>{"event whole"});
  {
    std::ofstream f(dir_ / "journal.jsonl", std::ios::binary | std::ios::app);
    f << R"(th": "jobs/j/checkpoint.h5"})" << "\n" << "garbage\n" << R"({"kind": "snapshot", "path": "x"})" << "\n";
  }
  EXPECT_EQ(reader.apply_new(in), 1);  // the finished line; the garbage and the record without a size skipped
  EXPECT_EQ(reader.damaged(), 2);
  EXPECT_EQ(in.lines.back(), "checkpoint jobs/j/checkpoint.h5");
}

TEST_F(SinkTest, ARecordTheStoreRefusedIsAppliedAgain) {
  JournalSink out(dir_);
  out.snapshot("jobs/j/snapshot_000.hdf5", 10, "aa");
  out.snapshot("jobs/j/snapshot_001.hdf5", 11, "bb");
  Recorder in;
  in.refuse = true;
  JournalReader reader(dir_);
  EXPECT_THROW(reader.apply_new(in), std::runtime_error);
  EXPECT_EQ(reader.apply_new(in), 2);
  EXPECT_EQ(in.lines, (std::vector<std::string>{"snapshot jobs/j/snapshot_000.hdf5 10 aa", "snapshot jobs/j/snapshot_001.hdf5 11 bb"}));
}

TEST_F(SinkTest, ProgressIsTheLatestAndAppliedOncePerChange) {
  JournalSink out(dir_);
  Recorder in;
  JournalReader reader(dir_);
  v1::Progress p;
  p.set_step(7);
  p.set_fraction(0.25);
  out.progress(p, false);
  p.set_step(9);
  out.progress(p, false);
  reader.apply_new(in);
  reader.apply_new(in);
  ASSERT_EQ(in.progress_lines.size(), 1u);
  EXPECT_EQ(in.progress_calls, 1);  // nothing new at the second read
  EXPECT_EQ(progress_from_json(in.progress_lines[0]).step(), 9);
  EXPECT_FALSE(fs::exists(dir_ / ".progress.json.tmp"));
  // A change within 5 s goes to the watchers, not to the store.
  p.set_step(11);
  out.progress(p, false);
  reader.apply_new(in);
  EXPECT_EQ(in.progress_calls, 2);
  EXPECT_EQ(in.progress_lines.size(), 1u);
}

// The observer of a real run reports the same through the journal as directly: the same snapshot
// files (names, sizes, SHA-256), in the same order, and the checkpoint.
TEST_F(SinkTest, ARunReportsTheSameThroughTheJournal) {
  const std::string scene_json =
      R"({"dimension":1,"t_end":0.1,"snapshots":3,"shock_tube":{"left":{"density":1,"pressure":1},)"
      R"("right":{"density":0.125,"pressure":0.1},"gamma":1.4,"particles":200}})";
  auto run_with = [&](JobSink& sink, const fs::path& data) {
    const fs::path dir = data / "jobs" / "job-00000000000000aa";
    fs::create_directories(dir);
    // checkpoint_seconds 0: a checkpoint at every step the driver offers one.
    JobObserver obs(sink, ObservedJob{"job-00000000000000aa", scene_json, data, dir, 0.0}, [] { return false; }, 0);
    scene::Scene sc = stored_scene(scene_json);
    sc.solver.threads = 1;
    const sim::Result r = sim::run(sc, obs);
    EXPECT_TRUE(r.ok) << r.error;
    EXPECT_FALSE(obs.error()) << *obs.error();
    return dir;
  };
  // HDF5 records its objects' times in a file, so two runs' snapshots differ in their SHA-256: each
  // record's checksum is checked against its own file, and the records compared without it.
  auto checked = [](const Recorder& r, const fs::path& data) {
    std::vector<std::string> out;
    for (const auto& l : r.lines) {
      if (l.rfind("snapshot ", 0) != 0) {
        out.push_back(l);
        continue;
      }
      const auto sha_at = l.rfind(' ');
      const std::string path = l.substr(9, l.find(' ', 9) - 9);
      std::int64_t size = 0;
      EXPECT_EQ(storage::sha256_file_hex(data / path, size), l.substr(sha_at + 1)) << l;
      out.push_back(l.substr(0, sha_at));
    }
    return out;
  };
  Recorder direct;
  run_with(direct, dir_ / "direct");
  const fs::path jdir = dir_ / "journal" / "jobs" / "job-00000000000000aa";
  fs::create_directories(jdir);
  JournalSink journal(jdir);
  run_with(journal, dir_ / "journal");
  Recorder replayed;
  JournalReader reader(jdir);
  reader.apply_new(replayed);
  EXPECT_EQ(reader.damaged(), 0);
  ASSERT_FALSE(direct.lines.empty());
  int snapshots = 0;
  for (const auto& l : direct.lines) snapshots += l.rfind("snapshot ", 0) == 0 ? 1 : 0;
  EXPECT_EQ(snapshots, 4);  // t = 0 and the three asked for
  EXPECT_EQ(checked(replayed, dir_ / "journal"), checked(direct, dir_ / "direct"));
}

// The server reads a batch job's files when its worker writes them (folder_watch.cpp): a file
// renamed into a watched folder, as progress.json and end.json are, wakes the wait with that folder's
// name at once; nothing else does, and a folder no longer followed stays quiet.
TEST_F(SinkTest, AWatchedFolderWakesTheWaitWhenAFileIsRenamedIntoIt) {
  using namespace std::chrono_literals;
  FolderWatch w;
  ASSERT_TRUE(w.ok());
  fs::create_directories(dir_ / "a");
  fs::create_directories(dir_ / "b");
  ASSERT_TRUE(w.add("job-a", dir_ / "a"));
  ASSERT_TRUE(w.add("job-b", dir_ / "b"));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(w.wait(50ms).ids.empty());
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 45ms);
  std::ofstream(dir_ / "a" / ".end.json.tmp") << "{}";
  fs::rename(dir_ / "a" / ".end.json.tmp", dir_ / "a" / "end.json");
  const auto t1 = std::chrono::steady_clock::now();
  const auto c = w.wait(5000ms);
  EXPECT_LT(std::chrono::steady_clock::now() - t1, 1000ms);
  EXPECT_EQ(c.ids, std::vector<std::string>{"job-a"});  // once, though three events came
  EXPECT_TRUE(w.wait(20ms).ids.empty());
  w.remove("job-b");
  std::ofstream(dir_ / "b" / "progress.json") << "{}";
  EXPECT_TRUE(w.wait(50ms).ids.empty());
  EXPECT_FALSE(w.add("job-c", dir_ / "missing"));
  EXPECT_EQ(network_fs_name(dir_), "");  // the test's temporary folder is local
}

}  // namespace
}  // namespace qdstar::server
