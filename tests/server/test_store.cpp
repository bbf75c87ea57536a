// Tests for server/storage/store: the SQLite job store (migrations, submit/dedup/idempotency, the
// queue, cancel, results and Q_D* points, paging, sweeps, concurrency and crash safety).
#include "storage/store.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace qdstar::storage {
namespace {

namespace fs = std::filesystem;
using Code = StoreError::Code;

/// A fresh directory under the test's temporary folder, removed at the end.
class TempDir {
 public:
  TempDir() {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("qdstar_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  fs::path db() const { return path_ / "qdstar.sqlite"; }

 private:
  fs::path path_;
};

JobRecord make_job(const std::string& id, const std::string& scene, int priority = 0) {
  JobRecord j;
  j.id = id;
  j.kind = "collision";
  j.scene_json = "{\"scene\":\"" + scene + "\"}";
  j.scene_hash = "hash-" + scene;
  j.priority = priority;
  j.particles = 1000;
  return j;
}

Code code_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const StoreError& e) {
    return e.code;
  }
  ADD_FAILURE() << "no StoreError thrown";
  return Code::kInternal;
}

/// Run `sql` on the file through a second, raw connection.
void raw_exec(const fs::path& file, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  const std::string msg = err != nullptr ? err : "";
  sqlite3_free(err);
  sqlite3_close(db);
  ASSERT_EQ(rc, SQLITE_OK) << msg;
}

TEST(Store, MigratesAnEmptyFileAndReopens) {
  TempDir d;
  {
    Store s(d.db());
    EXPECT_GE(Store::schema_version(), 1);
    EXPECT_EQ(s.file_schema_version(), Store::schema_version());
    EXPECT_EQ(s.integrity_check(), "ok");
    s.submit_job(make_job("job-1", "a"), 0);
  }
  {
    Store s(d.db());  // re-open: no migration runs again, the data is there
    EXPECT_EQ(s.file_schema_version(), Store::schema_version());
    ASSERT_TRUE(s.get_job("job-1").has_value());
    EXPECT_EQ(s.get_job("job-1")->scene_hash, "hash-a");
    EXPECT_EQ(s.integrity_check(), "ok");
  }
  // WAL mode is persistent in the file.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(d.db().c_str(), &db), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "PRAGMA journal_mode", -1, &st, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(st, 0)), "wal");
  sqlite3_finalize(st);
  sqlite3_close(db);
}

TEST(Store, RefusesAFileWithANewerSchema) {
  TempDir d;
  { Store s(d.db()); }
  const int newer = Store::schema_version() + 1;
  raw_exec(d.db(), "PRAGMA user_version = " + std::to_string(newer));
  try {
    Store s(d.db());
    FAIL() << "opened a newer file";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.code, Code::kInternal);
    const std::string what = e.what();
    EXPECT_NE(what.find(d.db().string()), std::string::npos) << what;
    EXPECT_NE(what.find(std::to_string(newer)), std::string::npos) << what;
    EXPECT_NE(what.find(std::to_string(Store::schema_version())), std::string::npos) << what;
  }
}

TEST(Store, RefusesAFileThatIsNotADatabase) {
  TempDir d;
  {
    std::FILE* f = std::fopen(d.db().c_str(), "wb");
    ASSERT_NE(f, nullptr);
    const std::string junk(4096, 'x');
    std::fwrite(junk.data(), 1, junk.size(), f);
    std::fclose(f);
  }
  try {
    Store s(d.db());
    FAIL() << "opened junk";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.code, Code::kInternal);
    EXPECT_NE(std::string(e.what()).find(d.db().string()), std::string::npos) << e.what();
  }
  EXPECT_EQ(code_of([&] { Store s(d.path() / "no" / "such" / "dir.sqlite"); }), Code::kInternal);
}

TEST(Store, SubmitRoundTripsEveryField) {
  TempDir d;
  Store s(d.db());
  JobRecord j = make_job("job-0123456789abcdef", "full", 7);
  j.idempotency_key = "key-1";
  j.labels = {{"team", "rocks"}, {"ünïcode", "välue \"quoted\""}};
  j.runs_on_worker = false;
  j.snapshots = {"a/snapshot_0000.hdf5"};
  const SubmitResult r = s.submit_job(j, 0);
  EXPECT_FALSE(r.existing);
  EXPECT_GT(r.job.seq, 0);
  EXPECT_GT(r.job.created_ms, 1'600'000'000'000);  // Unix ms
  const auto g = s.get_job(j.id);
  ASSERT_TRUE(g);
  EXPECT_EQ(g->state, kQueued);
  EXPECT_EQ(g->kind, "collision");
  EXPECT_EQ(g->scene_json, j.scene_json);
  EXPECT_EQ(g->idempotency_key, "key-1");
  EXPECT_EQ(g->priority, 7);
  EXPECT_EQ(g->labels, j.labels);
  EXPECT_EQ(g->particles, 1000);
  EXPECT_EQ(g->seq, r.job.seq);
  EXPECT_EQ(g->created_ms, r.job.created_ms);
  EXPECT_EQ(g->started_ms, 0);
  EXPECT_EQ(g->attempts, 0);
  EXPECT_FALSE(g->runs_on_worker);
  EXPECT_EQ(g->snapshots, j.snapshots);
  EXPECT_FALSE(g->cancel_requested);
  const auto ev = s.events(j.id);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, "state");
  EXPECT_EQ(ev[0].message, kQueued);
  EXPECT_FALSE(s.get_job("job-none").has_value());
  // The same id again is refused.
  EXPECT_EQ(code_of([&] { s.submit_job(make_job(j.id, "other"), 0); }), Code::kAlreadyExists);
  EXPECT_THROW(s.submit_job(make_job("", "empty-id"), 0), std::invalid_argument);
  // A parent or sweep that does not exist.
  JobRecord orphan = make_job("job-orphan", "orphan");
  orphan.parent_id = "job-missing";
  EXPECT_EQ(code_of([&] { s.submit_job(orphan, 0); }), Code::kNotFound);
}

TEST(Store, SubmitDedupAndIdempotency) {
  TempDir d;
  Store s(d.db());
  JobRecord a = make_job("job-a", "scene-1");
  a.idempotency_key = "k1";
  ASSERT_FALSE(s.submit_job(a, 0).existing);

  // Same key, same hash: the existing job.
  JobRecord a2 = make_job("job-a2", "scene-1");
  a2.idempotency_key = "k1";
  auto r = s.submit_job(a2, 0);
  EXPECT_TRUE(r.existing);
  EXPECT_EQ(r.job.id, "job-a");
  // Same key, another scene: refused, naming the key.
  JobRecord a3 = make_job("job-a3", "scene-2");
  a3.idempotency_key = "k1";
  try {
    s.submit_job(a3, 0);
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_EQ(e.code, Code::kAlreadyExists);
    EXPECT_NE(std::string(e.what()).find("k1"), std::string::npos);
  }
  // Same scene, no key: the existing job.
  r = s.submit_job(make_job("job-b", "scene-1"), 0);
  EXPECT_TRUE(r.existing);
  EXPECT_EQ(r.job.id, "job-a");
  // dedupe = false: a new job with the same scene.
  r = s.submit_job(make_job("job-c", "scene-1"), 0, false);
  EXPECT_FALSE(r.existing);
  EXPECT_EQ(r.job.id, "job-c");

  // A FAILED job's scene can be submitted again (and so a CANCELLED one's).
  ASSERT_FALSE(s.submit_job(make_job("job-f", "scene-f"), 0).existing);
  s.finish_job("job-f", kFailed, "boom", "");
  r = s.submit_job(make_job("job-f2", "scene-f"), 0);
  EXPECT_FALSE(r.existing);
  EXPECT_EQ(r.job.id, "job-f2");
  s.request_cancel("job-f2");
  r = s.submit_job(make_job("job-f3", "scene-f"), 0);
  EXPECT_FALSE(r.existing);
  // A COMPLETED one is reused.
  s.finish_job("job-f3", kCompleted, "", "{}");
  r = s.submit_job(make_job("job-f4", "scene-f"), 0);
  EXPECT_TRUE(r.existing);
  EXPECT_EQ(r.job.id, "job-f3");
  EXPECT_EQ(r.job.state, kCompleted);
}

// Ownership: deduplication, idempotency keys, lists and Q_D* points are per owner, so that one user's
// submission neither finds nor reveals another's (issue "Remote for real", item 2).
TEST(Store, OwnersDoNotShareJobsKeysOrPoints) {
  TempDir d;
  Store s(d.db());
  JobRecord a = make_job("job-a", "scene-1");
  a.owner = "alice";
  a.idempotency_key = "k";
  ASSERT_FALSE(s.submit_job(a, 0).existing);
  EXPECT_EQ(s.get_job("job-a")->owner, "alice");
  // Bob's identical scene under the same key: a job of his own, not alice's (and no ALREADY_EXISTS).
  JobRecord b = make_job("job-b", "scene-1");
  b.owner = "bob";
  b.idempotency_key = "k";
  auto r = s.submit_job(b, 0);
  EXPECT_FALSE(r.existing);
  EXPECT_EQ(r.job.id, "job-b");
  // His own key for another scene is refused as before; alice's key for another scene too.
  JobRecord b2 = make_job("job-b2", "scene-2");
  b2.owner = "bob";
  b2.idempotency_key = "k";
  EXPECT_EQ(code_of([&] { s.submit_job(b2, 0); }), Code::kAlreadyExists);
  // Without a key: each owner's scene finds their own job.
  JobRecord a3 = make_job("job-a3", "scene-1");
  a3.owner = "alice";
  r = s.submit_job(a3, 0);
  EXPECT_TRUE(r.existing);
  EXPECT_EQ(r.job.id, "job-a");
  JobRecord c = make_job("job-c", "scene-1");  // owner "": the local operator's
  EXPECT_FALSE(s.submit_job(c, 0).existing);

  JobFilter f;
  std::string next;
  EXPECT_EQ(s.list_jobs(f, 100, "", next).size(), 3u);
  f.owner = "alice";
  const auto mine = s.list_jobs(f, 100, "", next);
  ASSERT_EQ(mine.size(), 1u);
  EXPECT_EQ(mine[0].id, "job-a");
  f.owner = "";
  EXPECT_EQ(s.count_jobs(f), 1);

  // Q_D* points belong to their search's owner.
  for (const auto* id : {"job-a", "job-b"}) {
    QdstarPoint p;
    p.material = "basalt";
    p.target_radius = 1e4;
    p.speed = 3000;
    p.angle_degrees = 45;
    p.particles = 1000;
    p.qdstar = std::string(id) == "job-a" ? 100 : 200;
    p.rho0 = 2700;
    s.finish_job(id, kCompleted, "", "{}", p);
  }
  EXPECT_EQ(s.query_points("basalt", 3000, 45, 0, 1e-6).size(), 2u);
  const auto bobs = s.query_points("basalt", 3000, 45, 0, 1e-6, std::string("bob"));
  ASSERT_EQ(bobs.size(), 1u);
  EXPECT_EQ(bobs[0].job_id, "job-b");
  EXPECT_TRUE(s.query_points("basalt", 3000, 45, 0, 1e-6, std::string("carol")).empty());

  // Sweeps: the key is per owner, the jobs take the sweep's owner, lists filter by owner.
  auto sweep = [](const std::string& id, const std::string& owner) {
    SweepRecord w;
    w.id = id;
    w.request_hash = "same-request";
    w.idempotency_key = "sk";
    w.owner = owner;
    return w;
  };
  auto search = [](const std::string& id) {
    JobRecord j = make_job(id, id);
    j.kind = "qdstar";
    j.runs_on_worker = false;
    return j;
  };
  bool existing = true;
  s.submit_sweep(sweep("sweep-a", "alice"), {search("job-sa")}, existing);
  EXPECT_FALSE(existing);
  s.submit_sweep(sweep("sweep-b", "bob"), {search("job-sb")}, existing);
  EXPECT_FALSE(existing);
  EXPECT_EQ(s.get_job("job-sb")->owner, "bob");
  EXPECT_EQ(s.get_sweep("sweep-b")->owner, "bob");
  const auto bob_sweeps = s.list_sweeps({}, 100, "", next, std::string("bob"));
  ASSERT_EQ(bob_sweeps.size(), 1u);
  EXPECT_EQ(bob_sweeps[0].id, "sweep-b");
  EXPECT_EQ(s.list_sweeps({}, 100, "", next).size(), 2u);
}

TEST(Store, PerOwnerLimitsCountTopLevelJobsAndRunningWork) {
  TempDir d;
  Store s(d.db());
  const SubmitLimits two{0, 2};
  auto job = [](const std::string& id, const std::string& owner) {
    JobRecord j = make_job(id, id);
    j.owner = owner;
    return j;
  };
  ASSERT_FALSE(s.submit_job(job("job-a1", "alice"), two).existing);
  JobRecord search = job("job-a2", "alice");
  search.kind = "qdstar";
  search.runs_on_worker = false;
  ASSERT_FALSE(s.submit_job(search, two).existing);
  // Alice is at 2: a third is refused naming the limit; a trial of her search (it has a parent) is not.
  try {
    s.submit_job(job("job-a3", "alice"), two);
    FAIL() << "no limit";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.code, Code::kResourceExhausted);
    EXPECT_NE(std::string(e.what()).find("--max-jobs-per-user"), std::string::npos) << e.what();
  }
  JobRecord trial = job("job-a2-t1", "alice");
  trial.parent_id = "job-a2";
  EXPECT_FALSE(s.submit_job(trial, two).existing);
  // Bob is not held back by alice's jobs; a finished job of alice's frees a place.
  EXPECT_FALSE(s.submit_job(job("job-b1", "bob"), two).existing);
  s.finish_job("job-a1", kCompleted, "", "{}");
  EXPECT_FALSE(s.submit_job(job("job-a3", "alice"), two).existing);
  // A sweep counts each of its points.
  bool existing = false;
  SweepRecord w;
  w.id = "sweep-b";
  w.owner = "bob";
  std::vector<JobRecord> points;
  for (const auto* id : {"job-p1", "job-p2"}) {
    JobRecord p = make_job(id, id);
    p.kind = "qdstar";
    p.runs_on_worker = false;
    points.push_back(p);
  }
  EXPECT_EQ(code_of([&] { s.submit_sweep(w, points, existing, 2); }), Code::kResourceExhausted);
  EXPECT_FALSE(s.get_sweep("sweep-b").has_value());  // nothing stored
  points.pop_back();
  EXPECT_NO_THROW(s.submit_sweep(w, points, existing, 2));

  // Running work per owner: with one running job of alice's, the next claim skips her queued jobs.
  // Queued worker jobs now, oldest first: job-a2-t1 (alice), job-b1 (bob), job-a3 (alice).
  auto first = s.claim_next(1);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->id, "job-a2-t1");
  auto second = s.claim_next(1);
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->id, "job-b1");  // alice runs one already: her job-a3 waits
  EXPECT_FALSE(s.claim_next(1).has_value());  // alice and bob each run one
  auto third = s.claim_next(0);                // no limit
  ASSERT_TRUE(third.has_value());
  EXPECT_EQ(third->id, "job-a3");
}

TEST(Store, UsersTokensAndRevocation) {
  TempDir d;
  Store s(d.db());
  EXPECT_FALSE(s.has_users());
  s.add_user("alice", "hash-1", false);
  s.add_user("root", "hash-2", true);
  EXPECT_TRUE(s.has_users());
  auto u = s.user_by_token_hash("hash-1");
  ASSERT_TRUE(u.has_value());
  EXPECT_EQ(u->name, "alice");
  EXPECT_FALSE(u->admin);
  EXPECT_TRUE(s.user_by_token_hash("hash-2")->admin);
  EXPECT_FALSE(s.user_by_token_hash("hash-3").has_value());
  // One active token per user; a token's hash is one user's.
  EXPECT_EQ(code_of([&] { s.add_user("alice", "hash-9", false); }), Code::kAlreadyExists);
  EXPECT_ANY_THROW(s.add_user("bob", "hash-1", false));
  // Revoked: the token finds nobody from the next lookup on; the user stays listed.
  s.revoke_user("alice");
  EXPECT_FALSE(s.user_by_token_hash("hash-1").has_value());
  EXPECT_EQ(code_of([&] { s.revoke_user("alice"); }), Code::kFailedPrecondition);
  EXPECT_EQ(code_of([&] { s.revoke_user("nobody"); }), Code::kNotFound);
  const auto all = s.list_users();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].name, "alice");
  EXPECT_GT(all[0].revoked_ms, 0);
  EXPECT_EQ(all[1].revoked_ms, 0);
  EXPECT_TRUE(s.has_users());  // revoked users still count: tokens stay required
  // A new token for a revoked user: the new one works, the old one does not.
  s.add_user("alice", "hash-4", false);
  EXPECT_EQ(s.user_by_token_hash("hash-4")->name, "alice");
  EXPECT_FALSE(s.user_by_token_hash("hash-1").has_value());
}

TEST(Store, MaxQueuedCountsQueuedWorkerJobs) {
  TempDir d;
  Store s(d.db());
  s.submit_job(make_job("job-1", "1"), 2);
  s.submit_job(make_job("job-2", "2"), 2);
  try {
    s.submit_job(make_job("job-3", "3"), 2);
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_EQ(e.code, Code::kResourceExhausted);
  }
  // A duplicate is still found when the queue is full.
  EXPECT_TRUE(s.submit_job(make_job("job-1b", "1"), 2).existing);
  // A search job (not on a worker) is refused too while the queue is full, but once queued it does
  // not count against the limit.
  JobRecord search = make_job("job-s", "s");
  search.runs_on_worker = false;
  EXPECT_EQ(code_of([&] { s.submit_job(search, 2); }), Code::kResourceExhausted);
  ASSERT_TRUE(s.claim_next());
  s.submit_job(search, 2);
  s.submit_job(make_job("job-3", "3"), 2);  // 2 queued on workers now (job-2, job-3)
  EXPECT_EQ(code_of([&] { s.submit_job(make_job("job-4", "4"), 2); }), Code::kResourceExhausted);
  s.submit_job(make_job("job-4", "4"), 0);  // 0 = no limit
}

TEST(Store, ClaimOrderPriorityThenFifoAndAttempts) {
  TempDir d;
  Store s(d.db());
  s.submit_job(make_job("job-low1", "l1", 0), 0);
  s.submit_job(make_job("job-high1", "h1", 5), 0);
  s.submit_job(make_job("job-low2", "l2", 0), 0);
  s.submit_job(make_job("job-high2", "h2", 5), 0);
  JobRecord search = make_job("job-search", "s", 100);
  search.runs_on_worker = false;
  s.submit_job(search, 0);
  std::vector<std::string> order;
  while (auto j = s.claim_next()) {
    EXPECT_EQ(j->state, kRunning);
    EXPECT_EQ(j->attempts, 1);
    EXPECT_GT(j->started_ms, 0);
    order.push_back(j->id);
  }
  EXPECT_EQ(order, (std::vector<std::string>{"job-high1", "job-high2", "job-low1", "job-low2"}));
  EXPECT_EQ(s.get_job("job-search")->state, kQueued);  // never claimed by a worker

  // Requeue and claim again: attempts counts, started_ms is the first start.
  const auto first = s.get_job("job-low1");
  s.requeue("job-low1", "draining");
  EXPECT_EQ(s.get_job("job-low1")->state, kQueued);
  auto again = s.claim_next();
  ASSERT_TRUE(again);
  EXPECT_EQ(again->id, "job-low1");
  EXPECT_EQ(again->attempts, 2);
  EXPECT_EQ(again->started_ms, first->started_ms);
  EXPECT_EQ(s.get_job("job-low1")->attempts, 2);
  EXPECT_EQ(code_of([&] { s.requeue("job-search", "x"); }), Code::kFailedPrecondition);
  EXPECT_EQ(code_of([&] { s.requeue("job-none", "x"); }), Code::kNotFound);

  s.mark_running("job-search");
  const auto sj = s.get_job("job-search");
  EXPECT_EQ(sj->state, kRunning);
  EXPECT_GT(sj->started_ms, 0);
  EXPECT_EQ(sj->attempts, 0);
  s.mark_running("job-search");  // already running: no change
  s.finish_job("job-search", kCompleted, "", "{}");
  EXPECT_EQ(code_of([&] { s.mark_running("job-search"); }), Code::kFailedPrecondition);
}

TEST(Store, Cancel) {
  TempDir d;
  Store s(d.db());
  s.submit_job(make_job("job-q", "q"), 0);
  s.submit_job(make_job("job-r", "r"), 0);
  ASSERT_EQ(s.claim_next()->id, "job-q");
  s.submit_job(make_job("job-q2", "q2"), 0);

  // QUEUED: cancelled at once.
  const JobRecord q = s.request_cancel("job-q2");
  EXPECT_EQ(q.state, kCancelled);
  EXPECT_GT(q.finished_ms, 0);
  EXPECT_EQ(s.get_job("job-q2")->state, kCancelled);
  EXPECT_EQ(s.events("job-q2").back().message, kCancelled);

  // RUNNING: unchanged, with the flag.
  EXPECT_FALSE(s.cancel_requested("job-q"));
  const JobRecord r = s.request_cancel("job-q");
  EXPECT_EQ(r.state, kRunning);
  EXPECT_TRUE(r.cancel_requested);
  EXPECT_TRUE(s.cancel_requested("job-q"));
  EXPECT_EQ(s.get_job("job-q")->state, kRunning);
  EXPECT_EQ(s.request_cancel("job-q").state, kRunning);  // asking twice is fine
  s.finish_job("job-q", kCancelled, "cancelled", "");
  EXPECT_EQ(s.get_job("job-q")->state, kCancelled);

  // Final states and unknown ids.
  EXPECT_EQ(code_of([&] { s.request_cancel("job-q"); }), Code::kFailedPrecondition);
  EXPECT_EQ(code_of([&] { s.request_cancel("job-q2"); }), Code::kFailedPrecondition);
  EXPECT_EQ(code_of([&] { s.request_cancel("job-unknown"); }), Code::kNotFound);
  EXPECT_EQ(code_of([&] { s.cancel_requested("job-unknown"); }), Code::kNotFound);
}

TEST(Store, ProgressCheckpointSnapshotsEvents) {
  TempDir d;
  Store s(d.db());
  s.submit_job(make_job("job-1", "1"), 0);
  s.claim_next();
  s.set_progress("job-1", "{\"step\":3}");
  s.set_checkpoint("job-1", "jobs/job-1/checkpoint.h5");
  s.set_checkpoint("job-1", "jobs/job-1/checkpoint2.h5");
  s.add_snapshot("job-1", "jobs/job-1/snapshot_0000.hdf5");
  s.add_snapshot("job-1", "jobs/job-1/snapshot_0001.hdf5");
  s.add_event("job-1", "message", "hello");
  const auto j = s.get_job("job-1");
  EXPECT_EQ(j->progress_json, "{\"step\":3}");
  EXPECT_EQ(j->checkpoint, "jobs/job-1/checkpoint2.h5");
  EXPECT_EQ(j->snapshots, (std::vector<std::string>{"jobs/job-1/snapshot_0000.hdf5", "jobs/job-1/snapshot_0001.hdf5"}));
  const auto ev = s.events("job-1");
  std::vector<std::string> kinds;
  for (const auto& e : ev) kinds.push_back(e.kind);
  EXPECT_EQ(kinds, (std::vector<std::string>{"state", "state", "checkpoint", "checkpoint", "message"}));
  EXPECT_EQ(ev.back().message, "hello");
  for (std::size_t i = 1; i < ev.size(); ++i) EXPECT_GE(ev[i].time_ms, ev[i - 1].time_ms);
  EXPECT_EQ(code_of([&] { s.set_progress("job-x", "{}"); }), Code::kNotFound);
  EXPECT_EQ(code_of([&] { s.set_checkpoint("job-x", "c"); }), Code::kNotFound);
  EXPECT_EQ(code_of([&] { s.add_snapshot("job-x", "c"); }), Code::kNotFound);
  EXPECT_EQ(code_of([&] { s.add_event("job-x", "message", "m"); }), Code::kNotFound);
  EXPECT_EQ(code_of([&] { s.events("job-x"); }), Code::kNotFound);
}

QdstarPoint point(const std::string& material, double radius, double speed, double angle, std::int64_t n) {
  QdstarPoint p;
  p.material = material;
  p.impactor_material = material;
  p.target_radius = radius;
  p.speed = speed;
  p.angle_degrees = angle;
  p.particles = n;
  p.qdstar = 1e3 * radius;
  p.qdstar_uncertainty = 10;
  p.q_rd_star = 2e3 * radius;
  p.q_rd_star_uncertainty = 20;
  p.rho0 = 2700;
  p.status = "converged";
  p.runs = 9;
  return p;
}

TEST(Store, UnknownUncertaintiesRoundTripAsNaN) {
  // A resolution-limited search may have an estimate without a fit uncertainty (NaN): stored as
  // NULL (schema version 2) and read back as NaN, not refused and not 0.
  TempDir d;
  Store s(d.db());
  JobRecord j = make_job("job-nan", "job-nan");
  j.kind = "qdstar";
  j.runs_on_worker = false;
  s.submit_job(j, 0);
  s.mark_running("job-nan");
  QdstarPoint p = point("basalt", 1000, 3000, 45, 1000);
  p.qdstar_uncertainty = std::numeric_limits<double>::quiet_NaN();
  p.q_rd_star_uncertainty = std::numeric_limits<double>::quiet_NaN();
  p.status = "resolution-limited";
  s.finish_job("job-nan", kCompleted, "", "{}", p);
  const auto q = s.query_points("basalt", 3000, 45, 0, 1e-6);
  ASSERT_EQ(q.size(), 1u);
  EXPECT_TRUE(std::isnan(q[0].qdstar_uncertainty));
  EXPECT_TRUE(std::isnan(q[0].q_rd_star_uncertainty));
  EXPECT_EQ(q[0].qdstar, p.qdstar);
  EXPECT_EQ(q[0].status, "resolution-limited");
  EXPECT_GE(Store::schema_version(), 2);
}

TEST(Store, FinishJobAndQueryPoints) {
  TempDir d;
  Store s(d.db());
  struct P {
    std::string id;
    QdstarPoint p;
  };
  const std::vector<P> pts = {
      {"job-p1", point("basalt", 1000, 3000, 45, 10000)},
      {"job-p2", point("basalt", 100, 3000.0001, 45, 10000)},  // within 1e-4 relative
      {"job-p3", point("basalt", 100, 3000, 45, 50000)},
      {"job-p4", point("basalt", 500, 5000, 45, 10000)},       // another speed
      {"job-p5", point("basalt", 500, 3000, 0, 10000)},        // another angle
      {"job-p6", point("ice", 500, 3000, 45, 10000)},          // another material
  };
  for (const auto& [id, p] : pts) {
    JobRecord j = make_job(id, id);
    j.kind = "qdstar";
    j.runs_on_worker = false;
    s.submit_job(j, 0);
    s.mark_running(id);
    s.finish_job(id, kCompleted, "", "{\"ok\":true}", p);
  }
  const auto j = s.get_job("job-p1");
  EXPECT_EQ(j->state, kCompleted);
  EXPECT_GT(j->finished_ms, 0);
  EXPECT_EQ(j->summary_json, "{\"ok\":true}");
  EXPECT_EQ(s.events("job-p1").back().message, kCompleted);

  auto q = s.query_points("basalt", 3000, 45, 0, 1e-6);
  ASSERT_EQ(q.size(), 3u);
  EXPECT_EQ(q[0].job_id, "job-p2");  // radius 100, 10000 particles
  EXPECT_EQ(q[1].job_id, "job-p3");  // radius 100, 50000 particles
  EXPECT_EQ(q[2].job_id, "job-p1");  // radius 1000
  EXPECT_EQ(q[2].target_radius, 1000);
  EXPECT_EQ(q[2].qdstar, 1e6);
  EXPECT_EQ(q[2].q_rd_star_uncertainty, 20);
  EXPECT_EQ(q[2].rho0, 2700);
  EXPECT_EQ(q[2].status, "converged");
  EXPECT_EQ(q[2].runs, 9);
  EXPECT_EQ(q[2].impactor_material, "basalt");
  EXPECT_EQ(s.query_points("basalt", 3000, 45, 0, 0).size(), 2u);  // exact: not job-p2
  q = s.query_points("basalt", 3000, 45, 10000, 1e-6);
  ASSERT_EQ(q.size(), 2u);
  EXPECT_EQ(q[0].job_id, "job-p2");
  EXPECT_EQ(q[1].job_id, "job-p1");
  q = s.query_points("basalt", 3000, 0, 0, 1e-6);
  ASSERT_EQ(q.size(), 1u);
  EXPECT_EQ(q[0].job_id, "job-p5");
  EXPECT_EQ(s.query_points("ice", 3000, 45, 0, 1e-6).size(), 1u);
  EXPECT_TRUE(s.query_points("iron", 3000, 45, 0, 1e-6).empty());

  // Final jobs cannot be finished again; unknown ones are not found; states are checked.
  EXPECT_EQ(code_of([&] { s.finish_job("job-p1", kFailed, "again", ""); }), Code::kFailedPrecondition);
  EXPECT_EQ(code_of([&] { s.finish_job("job-zz", kFailed, "", ""); }), Code::kNotFound);
  s.submit_job(make_job("job-x", "x"), 0);
  EXPECT_THROW(s.finish_job("job-x", kRunning, "", ""), std::invalid_argument);
  // A QUEUED job can be finished (e.g. failed before it ran), with its error in the event.
  s.finish_job("job-x", kFailed, "no body", "");
  EXPECT_EQ(s.get_job("job-x")->error, "no body");
  EXPECT_EQ(s.events("job-x").back().message, "FAILED: no body");
}

TEST(Store, FinishJobIsAtomic) {
  TempDir d;
  Store s(d.db());
  s.submit_job(make_job("job-1", "1"), 0);
  s.claim_next();
  QdstarPoint bad = point("basalt", 1, 1, 1, 1);
  bad.job_id = "job-other";
  EXPECT_THROW(s.finish_job("job-1", kCompleted, "", "{}", bad), std::invalid_argument);
  EXPECT_EQ(s.get_job("job-1")->state, kRunning);
  EXPECT_TRUE(s.query_points("basalt", 1, 1, 0, 0).empty());
}

TEST(Store, RequeueAllRunningKeepsTheCheckpoint) {
  TempDir d;
  Store s(d.db());
  s.submit_job(make_job("job-1", "1"), 0);
  s.submit_job(make_job("job-2", "2"), 0);
  s.submit_job(make_job("job-3", "3"), 0);
  JobRecord search = make_job("job-s", "s");
  search.runs_on_worker = false;
  s.submit_job(search, 0);
  s.mark_running("job-s");
  s.claim_next();
  s.claim_next();
  s.set_checkpoint("job-1", "jobs/job-1/checkpoint.h5");
  const auto ids = s.requeue_all_running("qdstard restarted");
  EXPECT_EQ(ids, (std::vector<std::string>{"job-1", "job-2"}));
  const auto j = s.get_job("job-1");
  EXPECT_EQ(j->state, kQueued);
  EXPECT_EQ(j->checkpoint, "jobs/job-1/checkpoint.h5");
  EXPECT_EQ(s.events("job-1").back().kind, "restart");
  EXPECT_EQ(s.events("job-1").back().message, "qdstard restarted");
  EXPECT_EQ(s.get_job("job-3")->state, kQueued);
  EXPECT_EQ(s.get_job("job-s")->state, kRunning);  // search jobs are the server's, not a worker's
  // Claimed again in their original order.
  EXPECT_EQ(s.claim_next()->id, "job-1");
  EXPECT_TRUE(s.requeue_all_running("again") == std::vector<std::string>{"job-1"});
}

TEST(Store, ListPagesWithFilters) {
  TempDir d;
  Store s(d.db());
  JobRecord parent = make_job("job-parent", "parent");
  parent.kind = "qdstar";
  parent.runs_on_worker = false;
  s.submit_job(parent, 0);
  for (int i = 0; i < 25; ++i) {
    JobRecord j = make_job("job-" + std::to_string(100 + i), "scene-" + std::to_string(i));
    j.kind = i % 2 == 0 ? "collision" : "shock_tube";
    j.labels = {{"batch", i < 10 ? "one" : "two"}, {"i", std::to_string(i)}};
    if (i % 5 == 0) j.parent_id = "job-parent";
    s.submit_job(j, 0);
  }
  // Claim the first four worker jobs (job-100..103).
  for (int i = 0; i < 4; ++i) s.claim_next();

  auto all = [&](const JobFilter& f, int page) {
    std::vector<std::string> ids;
    std::string token, next;
    int pages = 0;
    do {
      const auto v = s.list_jobs(f, page, token, next);
      EXPECT_LE(static_cast<int>(v.size()), page);
      for (const auto& j : v) ids.push_back(j.id);
      token = next;
      ++pages;
    } while (!token.empty() && pages < 100);
    return std::make_pair(ids, pages);
  };

  // 26 jobs in three pages of 10, in seq order.
  auto [ids, pages] = all(JobFilter{}, 10);
  EXPECT_EQ(pages, 3);
  ASSERT_EQ(ids.size(), 26u);
  EXPECT_EQ(ids.front(), "job-parent");
  EXPECT_TRUE(std::is_sorted(ids.begin() + 1, ids.end()));
  EXPECT_EQ(s.count_jobs(JobFilter{}), 26);
  // Exactly one page when it fits: no next token.
  std::string next = "x";
  EXPECT_EQ(s.list_jobs(JobFilter{}, 26, "", next).size(), 26u);
  EXPECT_EQ(next, "");
  EXPECT_EQ(s.list_jobs(JobFilter{}, 0, "", next).size(), 26u);  // default page size

  JobFilter by_state;
  by_state.states = {kRunning};
  std::tie(ids, pages) = all(by_state, 3);
  EXPECT_EQ(ids, (std::vector<std::string>{"job-100", "job-101", "job-102", "job-103"}));
  EXPECT_EQ(pages, 2);
  by_state.states = {kRunning, kQueued};
  EXPECT_EQ(s.count_jobs(by_state), 26);

  JobFilter by_kind;
  by_kind.kind = "shock_tube";
  std::tie(ids, pages) = all(by_kind, 5);
  EXPECT_EQ(ids.size(), 12u);
  EXPECT_EQ(pages, 3);
  EXPECT_EQ(s.count_jobs(by_kind), 12);

  JobFilter by_parent;
  by_parent.parent_id = "job-parent";
  std::tie(ids, pages) = all(by_parent, 2);
  EXPECT_EQ(ids, (std::vector<std::string>{"job-100", "job-105", "job-110", "job-115", "job-120"}));
  EXPECT_EQ(pages, 3);

  JobFilter by_labels;
  by_labels.labels = {{"batch", "two"}};
  EXPECT_EQ(s.count_jobs(by_labels), 15);
  by_labels.labels = {{"batch", "two"}, {"i", "12"}};
  std::tie(ids, pages) = all(by_labels, 10);
  EXPECT_EQ(ids, (std::vector<std::string>{"job-112"}));
  by_labels.labels = {{"batch", "three"}};
  EXPECT_EQ(s.count_jobs(by_labels), 0);

  JobFilter combined;
  combined.kind = "collision";
  combined.labels = {{"batch", "one"}};
  combined.states = {kQueued};
  std::tie(ids, pages) = all(combined, 10);
  EXPECT_EQ(ids, (std::vector<std::string>{"job-104", "job-106", "job-108"}));

  // Malformed tokens are the caller's error; unknown states too.
  for (const char* bad : {"abc", "-1", "12x", "0", "99999999999999999999999"}) {
    try {
      s.list_jobs(JobFilter{}, 10, bad, next);
      ADD_FAILURE() << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind("page_token: ", 0), 0u) << e.what();
    }
  }
  JobFilter bad_state;
  bad_state.states = {"DONE"};
  EXPECT_THROW(s.count_jobs(bad_state), std::invalid_argument);
}

TEST(Store, Sweeps) {
  TempDir d;
  Store s(d.db());
  auto make_sweep = [](const std::string& id, const std::string& hash, const std::string& key) {
    SweepRecord w;
    w.id = id;
    w.name = "basalt curve";
    w.request_json = "{\"r\":\"" + hash + "\"}";
    w.request_hash = hash;
    w.idempotency_key = key;
    w.priority = 3;
    w.labels = {{"curve", "basalt"}};
    return w;
  };
  auto search_jobs = [](const std::string& prefix, int n) {
    std::vector<JobRecord> v;
    for (int i = 0; i < n; ++i) {
      JobRecord j = make_job(prefix + std::to_string(i), prefix + std::to_string(i));
      j.kind = "qdstar";
      j.runs_on_worker = false;
      v.push_back(j);
    }
    return v;
  };
  bool existing = true;
  const SweepRecord w = s.submit_sweep(make_sweep("sweep-1", "h1", "sk"), search_jobs("job-w1-", 3), existing);
  EXPECT_FALSE(existing);
  EXPECT_EQ(w.state, kQueued);
  EXPECT_GT(w.created_ms, 0);
  EXPECT_EQ(w.job_ids, (std::vector<std::string>{"job-w1-0", "job-w1-1", "job-w1-2"}));
  const auto g = s.get_sweep("sweep-1");
  ASSERT_TRUE(g);
  EXPECT_EQ(g->name, "basalt curve");
  EXPECT_EQ(g->request_json, "{\"r\":\"h1\"}");
  EXPECT_EQ(g->priority, 3);
  EXPECT_EQ(g->labels, w.labels);
  EXPECT_EQ(g->job_ids, w.job_ids);
  EXPECT_EQ(s.get_job("job-w1-1")->sweep_id, "sweep-1");
  EXPECT_FALSE(s.get_sweep("sweep-none"));
  JobFilter by_sweep;
  by_sweep.sweep_id = "sweep-1";
  EXPECT_EQ(s.count_jobs(by_sweep), 3);

  // Idempotency: same key and hash -> the existing sweep (no new jobs); another hash -> refused.
  const SweepRecord again = s.submit_sweep(make_sweep("sweep-2", "h1", "sk"), search_jobs("job-w2-", 3), existing);
  EXPECT_TRUE(existing);
  EXPECT_EQ(again.id, "sweep-1");
  EXPECT_FALSE(s.get_job("job-w2-0"));
  EXPECT_EQ(code_of([&] { s.submit_sweep(make_sweep("sweep-3", "h2", "sk"), search_jobs("job-w3-", 1), existing); }),
            Code::kAlreadyExists);
  EXPECT_FALSE(s.get_sweep("sweep-3"));
  EXPECT_FALSE(s.get_job("job-w3-0"));  // nothing of the refused sweep was written
  // A job id clash rolls the whole sweep back.
  EXPECT_EQ(code_of([&] { s.submit_sweep(make_sweep("sweep-4", "h4", ""), search_jobs("job-w1-", 1), existing); }),
            Code::kAlreadyExists);
  EXPECT_FALSE(s.get_sweep("sweep-4"));

  // State follows the jobs.
  s.refresh_sweep("sweep-1");
  EXPECT_EQ(s.get_sweep("sweep-1")->state, kQueued);
  s.mark_running("job-w1-0");
  s.refresh_sweep("sweep-1");
  EXPECT_EQ(s.get_sweep("sweep-1")->state, kRunning);
  s.finish_job("job-w1-0", kCompleted, "", "{}");
  s.finish_job("job-w1-1", kCompleted, "", "{}");
  s.refresh_sweep("sweep-1");
  EXPECT_EQ(s.get_sweep("sweep-1")->state, kRunning);
  EXPECT_EQ(s.get_sweep("sweep-1")->finished_ms, 0);
  s.finish_job("job-w1-2", kCompleted, "", "{}");
  s.refresh_sweep("sweep-1");
  EXPECT_EQ(s.get_sweep("sweep-1")->state, kCompleted);
  EXPECT_GT(s.get_sweep("sweep-1")->finished_ms, 0);
  EXPECT_EQ(code_of([&] { s.refresh_sweep("sweep-none"); }), Code::kNotFound);

  // One failed point: the sweep is FAILED once all are final.
  s.submit_sweep(make_sweep("sweep-5", "h5", ""), search_jobs("job-w5-", 2), existing);
  s.finish_job("job-w5-0", kFailed, "x", "");
  s.refresh_sweep("sweep-5");
  EXPECT_EQ(s.get_sweep("sweep-5")->state, kRunning);
  s.request_cancel("job-w5-1");
  s.refresh_sweep("sweep-5");
  EXPECT_EQ(s.get_sweep("sweep-5")->state, kFailed);
  // All cancelled: CANCELLED.
  s.submit_sweep(make_sweep("sweep-6", "h6", ""), search_jobs("job-w6-", 1), existing);
  s.request_cancel("job-w6-0");
  s.refresh_sweep("sweep-6");
  EXPECT_EQ(s.get_sweep("sweep-6")->state, kCancelled);
  for (int i = 7; i < 11; ++i) {
    s.submit_sweep(make_sweep("sweep-" + std::to_string(i), "h" + std::to_string(i), ""), {}, existing);
  }

  // Listing: 7 sweeps in three pages of 3; by state.
  std::vector<std::string> ids;
  std::string token, next;
  int pages = 0;
  do {
    for (const auto& x : s.list_sweeps({}, 3, token, next)) ids.push_back(x.id);
    token = next;
    ++pages;
  } while (!token.empty() && pages < 10);
  EXPECT_EQ(pages, 3);
  EXPECT_EQ(ids, (std::vector<std::string>{"sweep-1", "sweep-5", "sweep-6", "sweep-7", "sweep-8", "sweep-9",
                                               "sweep-10"}));
  const auto done = s.list_sweeps({kCompleted, kFailed}, 10, "", next);
  ASSERT_EQ(done.size(), 2u);
  EXPECT_EQ(done[0].id, "sweep-1");
  EXPECT_EQ(done[1].id, "sweep-5");
  EXPECT_EQ(next, "");
  EXPECT_THROW(s.list_sweeps({}, 3, "nope", next), std::invalid_argument);
}

TEST(Store, ConcurrentSubmitAndClaimAccountsForEveryJob) {
  TempDir d;
  Store s(d.db());
  constexpr int kSubmitters = 4, kPerSubmitter = 50, kTotal = kSubmitters * kPerSubmitter;
  std::atomic<int> submitted{0}, finished{0};
  std::mutex mu;
  std::map<std::string, int> claims;  // id -> times claimed
  std::vector<std::thread> threads;
  for (int t = 0; t < kSubmitters; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kPerSubmitter; ++i) {
        const std::string id = "job-" + std::to_string(t) + "-" + std::to_string(i);
        const auto r = s.submit_job(make_job(id, id, i % 3), 0);
        EXPECT_FALSE(r.existing);
        submitted.fetch_add(1);
      }
    });
  }
  for (int c = 0; c < 2; ++c) {
    threads.emplace_back([&] {
      while (finished.load() < kTotal) {
        auto j = s.claim_next();
        if (!j) {
          if (submitted.load() == kTotal && finished.load() >= kTotal) break;
          std::this_thread::yield();
          continue;
        }
        {
          std::lock_guard lk(mu);
          ++claims[j->id];
        }
        s.set_progress(j->id, "{}");
        s.finish_job(j->id, kCompleted, "", "{}");
        finished.fetch_add(1);
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(static_cast<int>(claims.size()), kTotal);
  for (const auto& [id, n] : claims) EXPECT_EQ(n, 1) << id;
  JobFilter done;
  done.states = {kCompleted};
  EXPECT_EQ(s.count_jobs(done), kTotal);
  EXPECT_EQ(s.count_jobs(JobFilter{}), kTotal);
  std::string next;
  for (const auto& j : s.list_jobs(JobFilter{}, 1000, "", next)) EXPECT_EQ(j.attempts, 1) << j.id;
  EXPECT_EQ(s.integrity_check(), "ok");
}

constexpr const char* kCrashEnv = "QDSTAR_STORE_CRASH_DB";

/// The child process of crash_mid_transaction (this binary again, a fresh process image, so that
/// no SQLite state is inherited through fork): through a raw connection it commits one job,
/// begins a write transaction with many changes (enough to spill into the WAL), and dies with
/// SIGKILL before committing. Exit codes 2..8 name the step that failed.
[[noreturn]] void write_and_die(const char* file) {
  sqlite3* db = nullptr;
  if (sqlite3_open(file, &db) != SQLITE_OK) ::_exit(2);
  sqlite3_busy_timeout(db, 5000);
  auto ok = [&](const char* sql) { return sqlite3_exec(db, sql, nullptr, nullptr, nullptr) == SQLITE_OK; };
  if (!ok("PRAGMA cache_size = 1")) ::_exit(3);
  if (!ok("INSERT INTO jobs (id, state, created_ms) VALUES ('job-committed', 'QUEUED', 1)")) ::_exit(4);
  if (!ok("BEGIN IMMEDIATE")) ::_exit(5);
  if (!ok("UPDATE jobs SET state = 'FAILED', error = 'half-written'")) ::_exit(6);
  if (!ok("WITH RECURSIVE n(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM n WHERE i < 5000) "
          "INSERT INTO jobs (id, state, created_ms, scene_json) "
          "SELECT 'job-ghost-' || i, 'QUEUED', 1, hex(randomblob(200)) FROM n")) {
    ::_exit(7);
  }
  ::kill(::getpid(), SIGKILL);
  ::_exit(8);  // not reached
}

// Before main(): in the child, do its work instead of running the tests.
[[maybe_unused]] const bool kIsCrashChild = [] {
  if (const char* file = std::getenv(kCrashEnv)) write_and_die(file);
  return false;
}();

/// Run write_and_die on `file` in a child process (this test binary again).
void crash_mid_transaction(const fs::path& file) {
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::setenv(kCrashEnv, file.c_str(), 1);
    ::execl("/proc/self/exe", "/proc/self/exe", nullptr);
    ::_exit(127);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "child exited with " << WEXITSTATUS(status);
  EXPECT_EQ(WTERMSIG(status), SIGKILL);
  // The killed writer's files: the WAL holds uncommitted frames, which a reader must ignore.
  EXPECT_TRUE(fs::exists(fs::path(file.string() + "-wal")));
}

TEST(Store, CrashMidTransactionLeavesThePreviousState) {
  TempDir d;
  {
    Store s(d.db());
    s.submit_job(make_job("job-before", "before"), 0);
  }
  crash_mid_transaction(d.db());
  Store s(d.db());
  EXPECT_EQ(s.integrity_check(), "ok");
  EXPECT_EQ(s.count_jobs(JobFilter{}), 2);  // job-before and job-committed, no ghosts
  EXPECT_EQ(s.get_job("job-before")->state, kQueued);
  EXPECT_EQ(s.get_job("job-committed")->state, kQueued);
  EXPECT_EQ(s.get_job("job-before")->error, "");
  EXPECT_FALSE(s.get_job("job-ghost-1"));
  // And the store still works.
  EXPECT_EQ(s.claim_next()->id, "job-before");
}

TEST(Store, StoreOpenDuringAnotherProcessCrash) {
  TempDir d;
  Store s(d.db());
  s.submit_job(make_job("job-before", "before"), 0);
  crash_mid_transaction(d.db());  // the Store's own connection stays open meanwhile
  EXPECT_EQ(s.count_jobs(JobFilter{}), 2);
  s.submit_job(make_job("job-after", "after"), 0);  // the dead writer's lock is gone
  EXPECT_EQ(s.count_jobs(JobFilter{}), 3);
  EXPECT_EQ(s.integrity_check(), "ok");
}

}  // namespace
}  // namespace qdstar::storage
