// Users and ownership (issue "Remote for real", item 2), in-process: the job manager on behalf of two
// users and an admin (without workers: jobs stay queued), and the Authenticator that finds the caller
// of a call from its "authorization" metadata; the limits per user (item 4) and the metrics' text
// (item 5). The same over gRPC and TLS, with `qdstard user` and
// the CLI, is in tests/e2e/service_test.py.
#include "auth.hpp"
#include "jobs.hpp"
#include "limits.hpp"

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>

namespace qdstar::server {
namespace {

namespace fs = std::filesystem;
namespace pb = google::protobuf;

v1::Scene from_json(const std::string& text) {
  v1::Scene s;
  if (!pb::util::JsonStringToMessage(text, &s).ok()) throw std::logic_error("bad test scene: " + text);
  return s;
}

v1::Scene sod_scene() {
  return from_json(R"({"dimension": 1, "t_end": 0.1, "shock_tube": {"left": {"density": 1, "velocity": 0,
      "pressure": 1}, "right": {"density": 0.125, "velocity": 0, "pressure": 0.1}, "gamma": 1.4, "particles": 100}})");
}

/// The status code and message of an ApiError thrown by `f` (OK and "" if none).
std::pair<grpc::StatusCode, std::string> error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ApiError& e) {
    return {e.code, e.message};
  }
  return {grpc::StatusCode::OK, ""};
}

class Ownership : public testing::Test {
 protected:
  void SetUp() override {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("qdstar_auth_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    ServeConfig cfg;
    cfg.data = dir_;
    m_ = std::make_unique<JobManager>(cfg);
  }
  void TearDown() override {
    m_.reset();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string submit(const Caller& who, const v1::Scene& scene, const std::string& key = "") {
    v1::SubmitJobRequest r;
    *r.mutable_scene() = scene;
    r.set_idempotency_key(key);
    return m_->submit_job(who, r).job().id();
  }
  fs::path dir_;
  std::unique_ptr<JobManager> m_;
  const Caller alice_{"alice", false}, bob_{"bob", false}, admin_{"root", true};
};

TEST_F(Ownership, AnotherUsersJobIsNotFoundAsAnUnknownIdIs) {
  const std::string job = submit(alice_, sod_scene());
  EXPECT_EQ(m_->get_job(alice_, job).owner(), "alice");
  const std::string unknown = "job-00000000000000ff";
  const auto not_there = error_of([&] { (void)m_->get_job(bob_, unknown); });
  ASSERT_EQ(not_there.first, grpc::StatusCode::NOT_FOUND);
  // Get (and so watch), cancel and fetch: NOT_FOUND with the message of an id that never existed.
  for (const auto& [what, call] : std::map<std::string, std::function<void(const std::string&)>>{
           {"get", [&](const std::string& id) { (void)m_->get_job(bob_, id); }},
           {"cancel", [&](const std::string& id) { (void)m_->cancel_job(bob_, id); }}}) {
    const auto e = error_of([&] { call(job); });
    EXPECT_EQ(e.first, grpc::StatusCode::NOT_FOUND) << what;
    const auto u = error_of([&] { call(unknown); });
    EXPECT_EQ(u.first, grpc::StatusCode::NOT_FOUND) << what;
    auto masked = e.second;
    masked.replace(masked.find(job), job.size(), unknown);
    EXPECT_EQ(masked, u.second) << what;
  }
  EXPECT_EQ(error_of([&] { (void)m_->snapshot_file(bob_, job, ""); }).first, grpc::StatusCode::NOT_FOUND);
  // Bob's cancel changed nothing; alice's own still works, and so does an admin's.
  EXPECT_EQ(m_->get_job(alice_, job).state(), v1::QUEUED);
  EXPECT_EQ(m_->get_job(admin_, job).owner(), "alice");
  EXPECT_EQ(m_->cancel_job(alice_, job).state(), v1::CANCELLED);
}

TEST_F(Ownership, ListsHoldOnlyTheCallersJobsAndAnAdminSeesAll) {
  const std::string a = submit(alice_, sod_scene());
  const std::string b = submit(bob_, sod_scene());  // the same scene: bob's own job, not alice's
  EXPECT_NE(a, b);
  v1::SubmitJobRequest again;
  *again.mutable_scene() = sod_scene();
  const auto r = m_->submit_job(bob_, again);
  EXPECT_TRUE(r.existing());
  EXPECT_EQ(r.job().id(), b);
  auto ids = [&](const Caller& who) {
    std::set<std::string> out;
    const v1::ListJobsResponse list = m_->list_jobs(who, {});
    for (const auto& j : list.jobs()) out.insert(j.id());
    return out;
  };
  EXPECT_EQ(ids(alice_), std::set<std::string>{a});
  EXPECT_EQ(ids(bob_), std::set<std::string>{b});
  EXPECT_EQ(ids(admin_), (std::set<std::string>{a, b}));
  EXPECT_TRUE(ids(Caller{"carol", false}).empty());
  // The local operator (a server without users) is an admin of owner "".
  EXPECT_EQ(ids(kLocalOperator), (std::set<std::string>{a, b}));
}

TEST_F(Ownership, SweepsTheirSearchesAndCurvesAreTheOwners) {
  v1::SubmitSweepRequest req;
  auto* g = req.mutable_grid();
  g->add_target_radii(10000);
  g->add_materials("basalt");
  g->add_speeds(3000);
  g->add_angles_degrees(45);
  g->add_particles(1000);
  req.set_idempotency_key("curve");
  const v1::Sweep sw = m_->submit_sweep(alice_, req).sweep();
  EXPECT_EQ(sw.owner(), "alice");
  ASSERT_EQ(sw.job_ids_size(), 1);
  const std::string search = sw.job_ids(0);
  // The search and the trial it queued are alice's.
  const v1::Job sj = m_->get_job(alice_, search);
  EXPECT_EQ(sj.owner(), "alice");
  ASSERT_GE(sj.children_size(), 1);
  EXPECT_EQ(m_->get_job(alice_, sj.children(0)).owner(), "alice");
  EXPECT_EQ(error_of([&] { (void)m_->get_job(bob_, sj.children(0)); }).first, grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(error_of([&] { (void)m_->get_sweep(bob_, sw.id()); }).first, grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(error_of([&] { (void)m_->cancel_sweep(bob_, sw.id()); }).first, grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(m_->list_sweeps(bob_, {}).sweeps_size(), 0);
  EXPECT_EQ(m_->list_sweeps(admin_, {}).sweeps_size(), 1);
  // Bob's sweep under the same key is his own (alice's key neither finds nor blocks it).
  const auto mine = m_->submit_sweep(bob_, req);
  EXPECT_FALSE(mine.existing());
  EXPECT_NE(mine.sweep().id(), sw.id());
  // Stored Q_D* points: alice's search completes; bob's curve does not show it, alice's and the admin's do.
  m_->store().finish_job(sj.children(0), storage::kCancelled, "test", "");
  storage::QdstarPoint p;
  p.material = "basalt";
  p.target_radius = 10000;
  p.speed = 3000;
  p.angle_degrees = 45;
  p.particles = 1000;
  p.qdstar = 1e3;
  p.rho0 = 2700;
  p.status = "converged";
  m_->store().finish_job(search, storage::kCompleted, "", "{}", p);
  v1::QueryCurveRequest q;
  q.set_material("basalt");
  q.set_speed(3000);
  q.set_angle_degrees(45);
  EXPECT_EQ(m_->curve(alice_, q).points_size(), 1);
  EXPECT_EQ(m_->curve(admin_, q).points_size(), 1);
  EXPECT_EQ(m_->curve(bob_, q).points_size(), 0);
}

using Metadata = std::multimap<grpc::string_ref, grpc::string_ref>;

Metadata bearer(const std::string& value) {
  static thread_local std::string keep;  // the metadata refers to it
  keep = value;
  return Metadata{{"authorization", keep}};
}

TEST_F(Ownership, TokensNameTheCallerAndARevokedOneFailsAtOnce) {
  Authenticator auth(m_->store());
  // No users: no token asked for; every caller is the local operator.
  EXPECT_FALSE(auth.enabled());
  const Caller op = auth.authenticate({});
  EXPECT_EQ(op.user, "");
  EXPECT_TRUE(op.admin);

  const std::string token = new_token(), root_token = new_token();
  m_->store().add_user("alice", token_hash(token), false);
  m_->store().add_user("root", token_hash(root_token), true);
  EXPECT_TRUE(auth.enabled());
  const Caller a = auth.authenticate(bearer("Bearer " + token));
  EXPECT_EQ(a.user, "alice");
  EXPECT_FALSE(a.admin);
  EXPECT_TRUE(auth.authenticate(bearer("bearer " + root_token)).admin);
  auto code = [&](const Metadata& md) {
    return error_of([&] { (void)auth.authenticate(md); }).first;
  };
  EXPECT_EQ(code({}), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(code(bearer(token)), grpc::StatusCode::UNAUTHENTICATED);             // no scheme
  EXPECT_EQ(code(bearer("Basic " + token)), grpc::StatusCode::UNAUTHENTICATED);  // another scheme
  EXPECT_EQ(code(bearer("Bearer " + new_token())), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(code(bearer("Bearer " + std::string(100000, 'x'))), grpc::StatusCode::UNAUTHENTICATED);
  // The message tells a user what to do, and never echoes the token.
  const auto missing = error_of([&] { (void)auth.authenticate({}); }).second;
  EXPECT_NE(missing.find("--token"), std::string::npos) << missing;
  EXPECT_EQ(error_of([&] { (void)auth.authenticate(bearer("Bearer " + token + "x")); }).second.find(token), std::string::npos);
  // Revoked: refused from the next call on, by the same Authenticator (no restart).
  m_->store().revoke_user("alice");
  EXPECT_EQ(code(bearer("Bearer " + token)), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(auth.authenticate(bearer("Bearer " + root_token)).admin);
}

TEST(Limits, CallRateIsABucketPerUser) {
  RateLimiter r(5);  // bursts of 10
  int admitted = 0;
  for (int i = 0; i < 30; ++i) {
    try {
      r.admit("alice");
      ++admitted;
    } catch (const ApiError& e) {
      EXPECT_EQ(e.code, grpc::StatusCode::RESOURCE_EXHAUSTED);
      EXPECT_NE(e.message.find("--max-calls-per-second"), std::string::npos) << e.message;
    }
  }
  EXPECT_GE(admitted, 10);
  EXPECT_LE(admitted, 12);  // the burst, and what 5 per second refill during the loop
  EXPECT_NO_THROW(r.admit("bob"));  // another user's bucket is full
  RateLimiter none(0);
  for (int i = 0; i < 1000; ++i) EXPECT_NO_THROW(none.admit("alice"));
}

// Failed authentications are counted per client address (charge), and a full count is seen before a
// token is looked up (has_room): the service then refuses that address whatever it sends.
TEST(Limits, FailedAuthenticationsAreABucketPerAddress) {
  RateLimiter failures(1);  // bursts of 10
  int charged = 0;
  while (failures.has_room("10.0.0.7") && charged < 100) {
    failures.charge("10.0.0.7");
    ++charged;
  }
  EXPECT_GE(charged, 10);
  EXPECT_LE(charged, 11);  // the burst, and what 1 per second refills during the loop
  failures.charge("10.0.0.7");  // never throws, and does not go below empty
  EXPECT_FALSE(failures.has_room("10.0.0.7"));
  EXPECT_TRUE(failures.has_room("10.0.0.8"));
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  EXPECT_TRUE(failures.has_room("10.0.0.7"));  // refilled at 1 per second
  RateLimiter none(0);
  for (int i = 0; i < 100; ++i) none.charge("x");
  EXPECT_TRUE(none.has_room("x"));

  EXPECT_EQ(peer_host("ipv4:10.0.0.7:51234"), "10.0.0.7");
  EXPECT_EQ(peer_host("ipv6:[::1]:5000"), "[::1]");
  EXPECT_EQ(peer_host("ipv6:%5B::1%5D:5000"), "%5B::1%5D");
  EXPECT_EQ(peer_host("unix:/run/q.sock"), "unix:/run/q.sock");
  EXPECT_EQ(peer_host(""), "");
}

TEST(Limits, WatchSlotsPerUserAndInAll) {
  StreamSlots slots(2, 3);
  {
    StreamSlots::Slot a1(slots, "alice"), a2(slots, "alice");
    const auto over = error_of([&] { StreamSlots::Slot a3(slots, "alice"); });
    EXPECT_EQ(over.first, grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_NE(over.second.find("--max-watches-per-user 2"), std::string::npos) << over.second;
    StreamSlots::Slot b1(slots, "bob");
    const auto full = error_of([&] { StreamSlots::Slot b2(slots, "bob"); });
    EXPECT_NE(full.second.find("--max-watches 3"), std::string::npos) << full.second;
    EXPECT_EQ(slots.open(), 3);
  }
  EXPECT_EQ(slots.open(), 0);  // each slot given back once
  StreamSlots::Slot again(slots, "alice");
  EXPECT_EQ(slots.open(), 1);
}

TEST_F(Ownership, MetricsCountCallsJobsAndBucketsCumulatively) {
  (void)submit(alice_, sod_scene());
  Metrics& x = m_->metrics();
  x.rpc("GetJob", grpc::StatusCode::NOT_FOUND);
  x.rpc("GetJob", grpc::StatusCode::NOT_FOUND);
  x.rpc("SubmitJob", grpc::StatusCode::OK);
  x.job_finished("collision", true, "COMPLETED", 2.0, 1000);
  x.job_finished("collision", false, "FAILED", 50.0, 500);
  const std::string t = x.text(m_->store(), dir_, 3);
  auto has = [&](const std::string& line) { return t.find("\n" + line + "\n") != std::string::npos; };
  EXPECT_TRUE(has("qdstar_rpcs_total{method=\"GetJob\",code=\"NOT_FOUND\"} 2")) << t;
  EXPECT_TRUE(has("qdstar_rpcs_total{method=\"SubmitJob\",code=\"OK\"} 1")) << t;
  EXPECT_TRUE(has("qdstar_jobs_finished_total{state=\"FAILED\"} 1")) << t;
  // Cumulative buckets: 2 s falls in le=3, 50 s in le=100; +Inf holds both.
  EXPECT_TRUE(has("qdstar_job_duration_seconds_bucket{kind=\"collision\",le=\"1\"} 0")) << t;
  EXPECT_TRUE(has("qdstar_job_duration_seconds_bucket{kind=\"collision\",le=\"3\"} 1")) << t;
  EXPECT_TRUE(has("qdstar_job_duration_seconds_bucket{kind=\"collision\",le=\"100\"} 2")) << t;
  EXPECT_TRUE(has("qdstar_job_duration_seconds_bucket{kind=\"collision\",le=\"+Inf\"} 2")) << t;
  EXPECT_TRUE(has("qdstar_job_duration_seconds_count{kind=\"collision\"} 2")) << t;
  EXPECT_TRUE(has("qdstar_trial_duration_seconds_count 1")) << t;  // only the trial
  EXPECT_TRUE(has("qdstar_particle_updates_total 1500")) << t;
  // Gauges from the store: alice's queued job (no workers run here).
  EXPECT_TRUE(has("qdstar_jobs{state=\"QUEUED\"} 1")) << t;
  EXPECT_TRUE(has("qdstar_queue_depth 1")) << t;
  EXPECT_TRUE(has("qdstar_watch_streams 3")) << t;
  EXPECT_NE(t.find("\nqdstar_disk_free_bytes "), std::string::npos);
}

TEST(Tokens, AreRandomHexOfTheirPrefixAndNamesAreChecked) {
  std::set<std::string> seen;
  for (int i = 0; i < 64; ++i) {
    const std::string t = new_token();
    ASSERT_EQ(t.size(), 4u + 64u);
    EXPECT_EQ(t.rfind("qds_", 0), 0u);
    EXPECT_EQ(t.find_first_not_of("0123456789abcdef", 4), std::string::npos) << t;
    seen.insert(t);
  }
  EXPECT_EQ(seen.size(), 64u);
  EXPECT_EQ(token_hash("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");  // FIPS 180-2
  for (const char* ok : {"alice", "a", "bob.smith", "lab-7_x"}) EXPECT_NO_THROW(check_user_name(ok)) << ok;
  for (const std::string& bad : {std::string(), std::string(".x"), std::string("-x"), std::string("a b"),
                                std::string("a/b"), std::string(65, 'a'), std::string("é")})
    EXPECT_THROW(check_user_name(bad), std::invalid_argument) << bad;
}

}  // namespace
}  // namespace qdstar::server
