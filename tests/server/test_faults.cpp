// Faults of the service found under test (issue "Remote for real", item 6), each with the test that
// failed before its fix. The job manager (server/jobs.cpp and the files it is split into) runs here
// in-process on a temporary data directory, with workers where a job must run.
//   F1  a job that keeps making progress is not failed after 5 restarts: attempts without a
//       checkpoint count, not restarts;
//   F2  temporary files of writes a kill -9 interrupted are removed at start-up;
//   F6  a damaged store is refused at start-up (quick_check), and so is a fresh store beside job
//       folders it does not know;
//   F11 a status message never quotes a huge input whole (the validation table has the requests);
//   F12 the watch hub forgets finished jobs (its memory does not grow with every job ever run).
// F5 (another job's checkpoint copied in) is in tests/e2e/service_test.py, which drains a real job.
#include "jobs.hpp"
#include "validation.hpp"

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>

namespace qdstar::server {
namespace {

namespace fs = std::filesystem;
namespace pb = google::protobuf;

v1::Scene sod_scene(double t_end) {
  v1::Scene s;
  const auto status = pb::util::JsonStringToMessage(
      R"({"dimension": 1, "t_end": )" + std::to_string(t_end) + R"(, "shock_tube": {
          "left": {"density": 1, "velocity": 0, "pressure": 1}, "right": {"density": 0.125, "velocity": 0, "pressure": 0.1},
          "gamma": 1.4, "particles": 100}})",
      &s);
  if (!status.ok()) throw std::logic_error(std::string(status.message()));
  return s;
}

std::string submit(JobManager& m, double t_end) {
  v1::SubmitJobRequest r;
  *r.mutable_scene() = sod_scene(t_end);
  return m.submit_job(kLocalOperator, r).job().id();
}

/// Wait (at most `seconds`) until the job is in a final state; its record then.
storage::JobRecord wait_final(JobManager& m, const std::string& id, double seconds = 120) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  for (;;) {
    auto j = m.store().get_job(id);
    if (!j) throw std::logic_error("no job " + id);
    if (storage::is_final_state(j->state) || std::chrono::steady_clock::now() > until) return *j;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

/// A process id no process has any more: a child that has exited and been reaped.
long dead_pid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return static_cast<long>(pid);
}

class Faults : public testing::Test {
 protected:
  void SetUp() override {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("qdstar_faults_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    cfg_.data = dir_;
    cfg_.workers = 1;
    cfg_.threads_per_job = 1;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
  ServeConfig cfg_;
};

TEST_F(Faults, F1JobThatCheckpointsSurvivesAnyNumberOfRestarts) {
  JobManager m(cfg_);
  const std::string id = submit(m, 0.05);
  // Eight attempts, each ended by a crash (requeue at the next start) after a checkpoint. The
  // checkpoint files are not there: each attempt starts again from t = 0 ("checkpoint unreadable").
  for (int k = 0; k < 8; ++k) {
    const auto claimed = m.store().claim_next();
    ASSERT_TRUE(claimed && claimed->id == id);
    EXPECT_EQ(claimed->attempts, k + 1);
    EXPECT_EQ(claimed->stalled_attempts, 1);  // the checkpoint of the attempt before reset it
    m.store().set_checkpoint(id, "jobs/" + id + "/checkpoint.h5");
    m.store().requeue_all_running("the server stopped while the job ran");
  }
  m.start();
  const auto done = wait_final(m, id);
  EXPECT_EQ(done.state, storage::kCompleted) << done.error;  // before the fix: FAILED, "gave up after 5 attempts"
  EXPECT_EQ(done.attempts, 9);
}

TEST_F(Faults, F1JobThatNeverCheckpointsIsGivenUpOn) {
  JobManager m(cfg_);
  const std::string id = submit(m, 0.05);
  for (int k = 0; k < 5; ++k) {
    const auto claimed = m.store().claim_next();
    ASSERT_TRUE(claimed);
    EXPECT_EQ(claimed->stalled_attempts, k + 1);
    m.store().requeue_all_running("the server stopped while the job ran");
  }
  m.start();
  const auto done = wait_final(m, id);
  EXPECT_EQ(done.state, storage::kFailed);
  EXPECT_NE(done.error.find("5 attempts in a row"), std::string::npos) << done.error;
  EXPECT_NE(done.error.find("before a checkpoint"), std::string::npos) << done.error;
}

TEST_F(Faults, F2TemporariesOfInterruptedWritesAreRemovedAtStart) {
  std::string id;
  {
    JobManager m(cfg_);
    id = submit(m, 0.05);
  }
  // What a kill -9 during a checkpoint and a snapshot write leaves in the job's folder.
  const fs::path job = dir_ / "jobs" / id;
  fs::create_directories(job);
  const long gone = dead_pid();
  const fs::path cp = job / (".checkpoint.h5.tmp-" + std::to_string(gone));
  const fs::path snap = job / (".snapshot_0001.hdf5.tmp-" + std::to_string(gone));
  const fs::path keep = job / "snapshot_0000.hdf5";
  // A restarted container's server has the PID of its predecessor (1): those files are stale too.
  const fs::path same_pid = job / (".summary.json.tmp-" + std::to_string(::getpid()));
  for (const auto& p : {cp, snap, keep, same_pid}) std::ofstream(p) << "partial";
  JobManager m(cfg_);
  EXPECT_FALSE(fs::exists(cp));
  EXPECT_FALSE(fs::exists(snap));
  EXPECT_FALSE(fs::exists(same_pid));
  EXPECT_TRUE(fs::exists(keep));
  EXPECT_TRUE(m.store().get_job(id).has_value());
}

TEST_F(Faults, F6FreshStoreBesideJobFoldersIsRefused) {
  {
    JobManager m(cfg_);
    (void)submit(m, 0.05);
    (void)submit(m, 0.06);
  }
  // The store truncated to 0 bytes (or deleted): its 2 job folders would be orphaned.
  fs::create_directories(dir_ / "jobs" / "job-0000000000000001");
  fs::create_directories(dir_ / "jobs" / "job-0000000000000002");
  fs::resize_file(dir_ / "qdstar.sqlite", 0);
  try {
    JobManager m(cfg_);
    FAIL() << "a fresh store beside job folders was accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("missing or empty"), std::string::npos) << what;
    EXPECT_NE(what.find("2 job folder(s)"), std::string::npos) << what;
  }
  EXPECT_EQ(fs::file_size(dir_ / "qdstar.sqlite"), 0u);  // nothing written
  fs::remove(dir_ / "qdstar.sqlite");
  EXPECT_THROW(JobManager m(cfg_), std::runtime_error);
  // With the folders moved away, a fresh store starts.
  fs::rename(dir_ / "jobs", dir_ / "jobs.old");
  EXPECT_NO_THROW(JobManager m(cfg_));
}

TEST_F(Faults, F6DamagedStoreIsRefusedAtStart) {
  {
    JobManager m(cfg_);
    for (int k = 0; k < 200; ++k) (void)submit(m, 0.01 + 1e-4 * k);  // several pages of jobs and events
  }
  const fs::path db = dir_ / "qdstar.sqlite";
  const auto size = fs::file_size(db);
  ASSERT_GT(size, 8u * 4096u);
  {
    // Garbage over the third page (a b-tree page of a table), as a failing disk leaves it.
    std::fstream f(db, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(2 * 4096);
    for (int i = 0; i < 4096; ++i) f.put(static_cast<char>((i * 131 + 7) & 0xff));
  }
  try {
    JobManager m(cfg_);
    FAIL() << "a damaged store was opened";  // before the fix: opened; the damage showed at a later write
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("qdstar.sqlite"), std::string::npos) << what;
    EXPECT_TRUE(what.find("damaged") != std::string::npos || what.find("malformed") != std::string::npos) << what;
  }
  EXPECT_EQ(fs::file_size(db), size);
}

TEST_F(Faults, F12HubForgetsFinishedJobs) {
  JobManager m(cfg_);
  // Jobs cancelled while queued: each had a hub entry from its submission.
  for (int k = 0; k < 400; ++k) (void)m.cancel_job(kLocalOperator, submit(m, 0.01 + 1e-4 * k));
  EXPECT_LE(m.hub().size(), Hub::kRetained);  // before the fix: 400, and one more for every job ever
  // Jobs that run to the end: their entries stay while they are among the last retired.
  m.start();
  const std::string a = submit(m, 0.03), b = submit(m, 0.04);
  EXPECT_EQ(wait_final(m, a).state, storage::kCompleted);
  EXPECT_EQ(wait_final(m, b).state, storage::kCompleted);
  // (b's last publish and retirement follow its final state in the store by a moment.)
  for (int k = 0; k < 100 && m.hub().size() > Hub::kRetained; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_LE(m.hub().size(), Hub::kRetained);
  EXPECT_GT(m.hub().version(b), 0u);  // the last one finished is still there for a late watcher
}

TEST(FaultsF11, StatusMessagesAreCappedAtACharacterBoundary) {
  EXPECT_EQ(capped("no job job-1"), "no job job-1");
  std::string two_byte;
  for (int i = 0; i < 300000; ++i) two_byte += "\xc3\xa9";  // U+00E9, 2 bytes each: 600,000 bytes
  const std::string c = capped("no job " + two_byte);
  EXPECT_LE(c.size(), 1024u + 40u);
  EXPECT_NE(c.find("more bytes)"), std::string::npos) << c.substr(c.size() - 60);
  const std::string kept = c.substr(0, c.find("... ("));
  EXPECT_EQ((kept.size() - 7) % 2, 0u);  // "no job " then whole characters only
  EXPECT_EQ(kept.substr(0, 7), "no job ");
}

}  // namespace
}  // namespace qdstar::server
