// Tests for client/output.cpp and client/watch.cpp: the JSON of get (summary fields at the top level,
// enums as names, snake_case, int64 as numbers), JSON input errors, tables and progress lines.
#include <gtest/gtest.h>

#include <cstdlib>
#include <ctime>

#include "common.hpp"
#include "output.hpp"
#include "watch.hpp"

#include <google/protobuf/util/json_util.h>

namespace qdstar::client {
namespace {

namespace pb = google::protobuf;

v1::Job completed_job() {
  v1::Job job;
  job.set_id("job-00000000000000ab");
  job.set_state(v1::COMPLETED);
  job.set_kind("qdstar");
  job.set_scene_hash("abc123");
  job.set_parent_id("job-00000000000000aa");
  job.set_priority(5);
  job.set_particles(1234);
  (*job.mutable_labels())["campaign"] = "ba99";
  job.mutable_scene()->mutable_solver()->set_scheme(v1::Solver::GSPH);
  job.mutable_progress()->set_step(5000000000LL);
  job.mutable_progress()->set_fraction(1.0);
  auto& fields = *job.mutable_summary()->mutable_fields();
  fields["largest_remnant_mass_fraction"].set_number_value(0.52);
  fields["qdstar"].set_number_value(1.2e4);
  fields["particles"].set_number_value(1240);  // the summary's count (with boundary layers) wins
  fields["ok"].set_bool_value(true);
  auto* run = fields["runs"].mutable_list_value()->add_values()->mutable_struct_value();
  (*run->mutable_fields())["q"].set_number_value(1e4);
  (*run->mutable_fields())["largest_remnant_mass_fraction"].set_number_value(0.6);
  return job;
}

TEST(ClientJobJson, SummaryFieldsAtTheTopLevel) {
  const Json j = job_json(completed_job());
  EXPECT_EQ(j["id"], "job-00000000000000ab");
  EXPECT_EQ(j["state"], "COMPLETED");
  EXPECT_DOUBLE_EQ(j["largest_remnant_mass_fraction"].get<double>(), 0.52);
  EXPECT_DOUBLE_EQ(j["qdstar"].get<double>(), 1.2e4);
  EXPECT_EQ(j["ok"], true);
  ASSERT_TRUE(j["runs"].is_array());
  EXPECT_DOUBLE_EQ(j["runs"][0]["q"].get<double>(), 1e4);
  EXPECT_TRUE(j["summary"].contains("qdstar"));  // the summary itself stays too
  EXPECT_EQ(j["particles"], 1240);               // summary.json's value
}

TEST(ClientJobJson, ProtoFieldNamesEnumNamesAndNumbers) {
  const Json j = job_json(completed_job());
  EXPECT_EQ(j["scene_hash"], "abc123");
  EXPECT_EQ(j["parent_id"], "job-00000000000000aa");
  EXPECT_EQ(j["labels"]["campaign"], "ba99");
  EXPECT_EQ(j["scene"]["solver"]["scheme"], "GSPH");
  EXPECT_TRUE(j["progress"]["step"].is_number_integer());
  EXPECT_EQ(j["progress"]["step"].get<long long>(), 5000000000LL);
  EXPECT_FALSE(j.contains("sceneHash"));
  v1::Job queued = completed_job();
  queued.clear_summary();
  EXPECT_EQ(job_json(queued)["particles"], 1234);  // the Job's int64, as a number
}

// The summary's error wins where it says something; an empty one does not hide the Job's reason.
TEST(ClientJobJson, AnEmptySummaryErrorKeepsTheJobsReason) {
  v1::Job job = completed_job();
  job.set_state(v1::FAILED);
  job.set_error("no space left on device (/data: 12 KiB free)");
  (*job.mutable_summary()->mutable_fields())["error"].set_string_value("");
  EXPECT_EQ(job_json(job)["error"], "no space left on device (/data: 12 KiB free)");
  (*job.mutable_summary()->mutable_fields())["error"].set_string_value("energy error 0.2 above 0.1");
  EXPECT_EQ(job_json(job)["error"], "energy error 0.2 above 0.1");
  job.clear_error();
  (*job.mutable_summary()->mutable_fields())["error"].set_string_value("");
  EXPECT_EQ(job_json(job)["error"], "");
}

TEST(ClientJobJson, StateAlwaysPresentAndOneLine) {
  v1::Job job;
  job.set_id("job-1");
  const Json j = job_json(job);
  EXPECT_EQ(j["state"], "STATE_UNSPECIFIED");
  const std::string line = json_line(job_json(completed_job()));
  EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_EQ(line.rfind("{\"id\":\"job-00000000000000ab\",\"state\":\"COMPLETED\"", 0), 0u) << line;
}

TEST(ClientJobJson, HugeInt64StaysAString) {
  v1::Job job;
  job.set_particles(1LL << 60);
  EXPECT_TRUE(job_json(job)["particles"].is_string());
}

std::string usage_error(std::string_view text, google::protobuf::Message& msg) {
  try {
    parse_json_message(text, msg, "invalid scene s.json");
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(ClientJsonInput, UnknownFieldsNamedWithTheirPath) {
  v1::Scene scene;
  const std::string e = usage_error(R"({"solver": {"shceme": "GSPH"}, "noh": {}})", scene);
  EXPECT_NE(e.find("invalid scene s.json: solver.shceme: unknown field"), std::string::npos) << e;
  EXPECT_NE(e.find("scheme"), std::string::npos) << e;
  v1::SubmitSweepRequest sweep;
  const std::string e2 = usage_error(R"({"list": {"scenes": [{"noh": {}}, {"noh": {"parts": 3}}]}})", sweep);
  EXPECT_NE(e2.find("list.scenes[1].noh.parts: unknown field"), std::string::npos) << e2;
}

TEST(ClientJsonInput, BadValuesAndBadJson) {
  v1::Scene scene;
  EXPECT_NE(usage_error(R"({"solver": {"riemann": "HLLC"}})", scene).find("solver.riemann"), std::string::npos);
  EXPECT_NE(usage_error("{bad", scene).find("not valid JSON"), std::string::npos);
  EXPECT_NE(usage_error("[1]", scene).find("expected a JSON object"), std::string::npos);
  EXPECT_EQ(usage_error(R"({"tEnd": 0.1, "noh": {"particles": 10}})", scene), "");  // JSON names too
  v1::Scene ok;
  parse_json_message(R"({"dimension": 2, "solver": {"scheme": "SPH"}, "noh": {"particles": 10}})", ok, "x");
  EXPECT_EQ(ok.dimension(), 2);
  EXPECT_EQ(ok.solver().scheme(), v1::Solver::SPH);
  EXPECT_EQ(ok.noh().particles(), 10);
}

TEST(ClientJsonInput, LabelsAndStates) {
  const auto labels = parse_labels({"a=1", "b=x=y", "c="});
  EXPECT_EQ(labels.at("a"), "1");
  EXPECT_EQ(labels.at("b"), "x=y");
  EXPECT_EQ(labels.at("c"), "");
  EXPECT_THROW(parse_labels({"novalue"}), UsageError);
  EXPECT_THROW(parse_labels({"=v"}), UsageError);
  EXPECT_EQ(parse_state("running"), v1::RUNNING);
  EXPECT_EQ(parse_state("CANCELLED"), v1::CANCELLED);
  EXPECT_THROW(parse_state("done"), UsageError);
  EXPECT_THROW(parse_state("STATE_UNSPECIFIED"), UsageError);
}

TEST(ClientTables, AlignedColumns) {
  const std::string t = format_table({{"ID"}, {"N", true}, {"NOTE"}}, {{"a", "1", "x"}, {"bbb", "100", ""}});
  EXPECT_EQ(t,
            "ID     N  NOTE\n"
            "a      1  x\n"
            "bbb  100\n");
}

TEST(ClientTables, JobsTableRow) {
  setenv("TZ", "UTC", 1);
  tzset();
  v1::Job job = completed_job();
  job.mutable_created_at()->set_seconds(1700000000);
  v1::Job running;
  running.set_id("job-00000000000000ac");
  running.set_state(v1::RUNNING);
  running.set_kind("collision");
  running.set_particles(20000);
  running.mutable_progress()->set_fraction(0.425);
  running.mutable_progress()->set_largest_remnant_mass_fraction(0.61);
  running.set_executor("slurm");
  running.set_slurm_job_id("4711");
  job.set_executor("local");
  const std::string t = jobs_table({job, running});
  EXPECT_EQ(t,
            "ID                    STATE      KIND       PRIORITY  PARTICLES  CREATED              PROGRESS  RUNS        RESULT\n"
            "job-00000000000000ab  COMPLETED  qdstar            5       1234  2023-11-14 22:13:20    100.0%  local       "
            "Q_D*=1.2e+04 J/kg\n"
            "job-00000000000000ac  RUNNING    collision         0      20000  -                       42.5%  slurm 4711  "
            "M_lr/M_t~0.610\n");
  v1::Job queued;
  EXPECT_EQ(runs_on(queued), "-");
  running.set_slurm_submissions(2);
  EXPECT_NE(job_details(running).find("slurm, batch job 4711 (2 submissions)"), std::string::npos) << job_details(running);
}

TEST(ClientTables, CurveTableSaysHowConverged) {
  v1::QdstarCurve c;
  auto* lo = c.add_points();
  lo->set_target_radius(1e4);
  lo->set_qdstar(9000);
  lo->set_particles(5000);
  lo->set_status("converged");
  lo->set_runs(3);
  lo->set_job_id("job-a");
  auto* hi = c.add_points();
  *hi = *lo;
  hi->set_qdstar(6000);
  hi->set_particles(20000);
  hi->set_resolution_change(6000.0 / 9000.0 - 1.0);
  hi->set_lower_particles(5000);
  hi->set_job_id("job-b");
  const std::string t = curve_table(c);
  EXPECT_NE(t.find("VS LOWER N"), std::string::npos) << t;
  EXPECT_NE(t.find("-33.3% (5000)"), std::string::npos) << t;
  const auto first_row = t.substr(t.find('\n') + 1, t.find("job-a") - t.find('\n'));
  EXPECT_NE(first_row.find(" - "), std::string::npos) << first_row;  // no lower resolution: a dash
  EXPECT_EQ(first_row.find('%'), std::string::npos) << first_row;
}

TEST(ClientTables, ResultReadThroughTheTypedSummary) {
  // A list's brief summary and a whole one go through the same mapping (common/results).
  v1::Job collision;
  collision.set_state(v1::COMPLETED);
  ASSERT_TRUE(pb::util::JsonStringToMessage(
                  R"({"ok": true, "specific_impact_energy": 5175, "largest_remnant_mass_fraction": 0.6324})",
                  collision.mutable_summary()).ok());
  EXPECT_EQ(result_text(collision), "M_lr/M_t=0.632");
  const results::Result r = summary_result(collision);
  const auto* c = r.get<results::CollisionResult>();
  ASSERT_NE(c, nullptr);
  ASSERT_TRUE(c->outcome.has_value());
  EXPECT_EQ(c->outcome->specific_impact_energy, 5175);
  v1::Job failed;
  failed.set_state(v1::FAILED);
  failed.set_error("time step fell below the minimum");
  ASSERT_TRUE(pb::util::JsonStringToMessage(R"({"ok": false, "qdstar": null})", failed.mutable_summary()).ok());
  EXPECT_EQ(result_text(failed), "time step fell below the minimum");  // no estimate: the error
  EXPECT_EQ(summary_result(v1::Job{}).ok, false);
}

TEST(ClientProgress, PointTextNamesOnlyAGivenMaterial) {
  v1::Scene sc;
  sc.mutable_qdstar()->mutable_target()->set_radius(3e3);
  sc.mutable_qdstar()->set_speed(5000);
  sc.mutable_qdstar()->set_angle_degrees(0);
  EXPECT_EQ(point_text(sc), "R=3 km v=5000 m/s 0deg");
  sc.mutable_qdstar()->mutable_target()->set_material("ice");
  sc.mutable_qdstar()->set_impactor_material("iron");
  EXPECT_EQ(point_text(sc), "ice<-iron R=3 km v=5000 m/s 0deg");
}

TEST(ClientTables, DetailsAndTimes) {
  setenv("TZ", "UTC", 1);
  tzset();
  google::protobuf::Timestamp t;
  EXPECT_EQ(format_time(t), "-");
  t.set_seconds(1700000000);
  EXPECT_EQ(format_time(t), "2023-11-14 22:13:20");
  const std::string d = job_details(completed_job());
  EXPECT_NE(d.find("\nstate       COMPLETED\n"), std::string::npos) << d;
  EXPECT_NE(d.find("  largest_remnant_mass_fraction  0.52\n"), std::string::npos) << d;
  EXPECT_NE(d.find("runs:\n"), std::string::npos) << d;
}

TEST(ClientInput, LengthsInMetresOrWithAUnit) {
  EXPECT_EQ(parse_length("10000", "--radii"), 1e4);
  EXPECT_EQ(parse_length("1e4", "--radii"), 1e4);
  EXPECT_EQ(parse_length("10km", "--radii"), 1e4);
  EXPECT_EQ(parse_length(" 2.5 km", "--radii"), 2500.0);
  EXPECT_EQ(parse_length("500m", "--radii"), 500.0);
  for (const char* bad : {"", "km", "10 mi", "ten", "-5km", "0", "1e400", "10kmm"}) {
    try {
      parse_length(bad, "--radii");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const UsageError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--radii: ", 0), 0u) << e.what();
    }
  }
}

TEST(ClientProgress, TextNamesEveryQuantity) {
  v1::Progress p;
  p.set_fraction(0.42);
  p.set_phase("hydro");
  p.set_step(120);
  p.set_time(840);
  p.set_t_end(2000);
  p.set_dt(0.12);
  p.set_energy_relative_error(1e-4);
  p.set_largest_remnant_mass_fraction(0.62);
  p.set_eta_seconds(185);
  EXPECT_EQ(progress_text(p), "42.0% hydro ETA 3m05s M_lr/M_t=0.620 step 120 t=840/2e+03 s dt=1.20e-01 s dE=1.0e-04");
  p.set_eta_seconds(-1);
  EXPECT_EQ(progress_text(p).substr(0, 17), "42.0% hydro ETA ?");
}

// Individual time steps: the particle-updates against N x steps at the smallest bin.
TEST(ClientProgress, TextSaysWhatIndividualStepsSaved) {
  v1::Progress p;
  p.set_fraction(0.5);
  p.set_phase("hydro");
  p.set_step(10);
  p.set_time(1);
  p.set_t_end(2);
  p.set_dt(0.1);
  const std::string global = progress_text(p);
  EXPECT_EQ(global.find("updates"), std::string::npos);
  p.set_particle_updates(7570);
  p.set_global_updates(10000);
  EXPECT_EQ(progress_text(p), global + " updates 0.76 of N x steps");
}

TEST(ClientProgress, SweepLinesLimitedToTheTerminal) {
  v1::SweepUpdate u;
  u.mutable_sweep()->set_id("sweep-1");
  u.mutable_sweep()->set_points(10);
  u.mutable_sweep()->set_completed(3);
  u.mutable_sweep()->set_fraction(0.35);
  u.mutable_sweep()->set_state(v1::RUNNING);
  for (int i = 0; i < 10; ++i) {
    auto* j = u.add_jobs();
    j->set_id("job-" + std::to_string(i));
    j->set_state(i == 7 ? v1::RUNNING : i < 3 ? v1::COMPLETED : v1::QUEUED);
    auto* q = j->mutable_scene()->mutable_qdstar();
    q->mutable_target()->set_radius(1e4);
    q->mutable_target()->set_material("basalt");
    q->set_speed(3000);
    q->set_angle_degrees(45);
  }
  Terminal term;
  term.rows = 7;  // room for 4 jobs, "... more" and the total
  const auto lines = sweep_lines(u, term);
  ASSERT_EQ(lines.size(), 6u);
  EXPECT_NE(lines[0].find("job-0 COMPLETED basalt R=10 km v=3000 m/s 45deg"), std::string::npos) << lines[0];
  EXPECT_NE(lines[3].find("job-7 RUNNING"), std::string::npos) << lines[3];  // running first, in sweep order
  EXPECT_EQ(lines[4], "  ... 6 more");
  EXPECT_EQ(lines[5].rfind("sweep-1 [", 0), 0u);
  EXPECT_NE(lines[5].find("35.0% 3/10 completed"), std::string::npos) << lines[5];
}

v1::SweepUpdate two_point_sweep(v1::State a, int trials_a, v1::State b, int trials_b, int completed) {
  v1::SweepUpdate u;
  auto* s = u.mutable_sweep();
  s->set_id("sweep-1");
  s->set_points(2);
  s->set_completed(completed);
  s->set_state(completed == 2 ? v1::COMPLETED : v1::RUNNING);
  const std::pair<v1::State, int> jobs[] = {{a, trials_a}, {b, trials_b}};
  for (int i = 0; i < 2; ++i) {
    auto* j = u.add_jobs();
    j->set_id("job-" + std::to_string(i));
    j->set_state(jobs[i].first);
    j->mutable_progress()->set_trials_done(jobs[i].second);
    j->mutable_progress()->set_fraction(0.1 * jobs[i].second);
    auto* q = j->mutable_scene()->mutable_qdstar();
    q->mutable_target()->set_radius(1e4 * (i + 1));
    q->mutable_target()->set_material("basalt");
    q->set_speed(3000);
    q->set_angle_degrees(45);
  }
  return u;
}

TEST(ClientProgress, SweepLogLinesOnlyForChanges) {
  SweepChanges changes;
  auto u = two_point_sweep(v1::RUNNING, 0, v1::QUEUED, 0, 0);
  auto lines = sweep_change_lines(u, changes.diff(u));
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "job-0 basalt R=10 km v=3000 m/s 45deg: trial 1 started");
  EXPECT_EQ(lines[1], "job-1 basalt R=20 km v=3000 m/s 45deg: QUEUED");
  EXPECT_EQ(lines[2], "sweep-1 RUNNING: 0/2 points done");

  // The same sweep again with only a trial's fraction moved: nothing to say.
  u.mutable_jobs(0)->mutable_progress()->set_fraction(0.05);
  EXPECT_TRUE(changes.diff(u).empty());

  u = two_point_sweep(v1::RUNNING, 2, v1::RUNNING, 0, 0);
  lines = sweep_change_lines(u, changes.diff(u));
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0], "job-0 basalt R=10 km v=3000 m/s 45deg: trial 1 finished");
  EXPECT_EQ(lines[1], "job-0 basalt R=10 km v=3000 m/s 45deg: trial 2 finished");
  EXPECT_EQ(lines[2], "job-0 basalt R=10 km v=3000 m/s 45deg: trial 3 started");
  EXPECT_EQ(lines[3], "job-1 basalt R=20 km v=3000 m/s 45deg: trial 1 started");

  u = two_point_sweep(v1::COMPLETED, 3, v1::COMPLETED, 1, 2);
  (*u.mutable_jobs(0)->mutable_summary()->mutable_fields())["qdstar"].set_number_value(12345);
  const auto changed = changes.diff(u);
  ASSERT_EQ(changed.size(), 3u);
  EXPECT_EQ(changed[2].job, nullptr);  // the sweep last
  lines = sweep_change_lines(u, changed);
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(lines[0], "job-0 basalt R=10 km v=3000 m/s 45deg: trial 3 finished");
  EXPECT_EQ(lines[1], "job-0 basalt R=10 km v=3000 m/s 45deg: COMPLETED Q_D*=1.23e+04 J/kg after 3 trials");
  EXPECT_EQ(lines[2], "job-1 basalt R=20 km v=3000 m/s 45deg: trial 1 finished");
  EXPECT_EQ(lines[3].rfind("job-1 basalt R=20 km v=3000 m/s 45deg: COMPLETED", 0), 0u) << lines[3];
  EXPECT_EQ(lines[4], "sweep-1 COMPLETED: 2/2 points done");
  EXPECT_TRUE(changes.diff(u).empty());
}

}  // namespace
}  // namespace qdstar::client
