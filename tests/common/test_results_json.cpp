// The one JSON mapping of results::Result (common/results/results_json.hpp): the summary.json layout
// (core and scene fields at the top level, metrics in "metrics", runs and history as arrays of
// objects of numbers, non-finite numbers as null) and the round trip back into the same structs.
#include "results/results_json.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace qdstar::results {
namespace {

using nlohmann::json;

Result core() {
  Result r;
  r.ok = true;
  r.steps = 120;
  r.wall_seconds = 2.5;
  r.particles = 800;
  r.t_end = 130.25;
  r.energy_relative_error = 1.5e-6;
  r.physics = {"self-gravity: on", "hydro phase: 0 to 127 s"};
  return r;
}

Result collision() {
  Result r = core();
  auto& c = r.as<CollisionResult>();
  c.history.push_back({0.0, 1, 1.0, 0.01, 0.02, 0.0, 2, 0.5});
  c.history.push_back({10.0, 2, 0.9, 0.05, 0.1, 0.001, 7, 0.25});
  CollisionOutcome o;
  o.largest_remnant_mass_fraction = 0.9;
  o.largest_remnant_mass_fraction_total = 0.85;
  o.second_remnant_mass_fraction = 0.05;
  o.escaping_mass_fraction = 0.1;
  o.vaporised_mass_fraction = 0.001;
  o.fragments = 7;
  o.specific_impact_energy = 1.2e4;
  o.reduced_specific_impact_energy = 1.1e4;
  o.target_mass = 1e19;
  o.impactor_mass = 1e17;
  o.impactor_particles = 8;
  o.impactor_radius = 2e4;
  o.largest_remnant_converged = true;
  o.cold_floor_energy_fraction = 1e-3;
  o.vaporised_mass_fraction_peak = 0.002;
  o.hydro_end_time = 127.5;
  o.peak_pressure = 2e10;
  o.cold_floor_energy = 2e21;
  c.outcome = o;
  c.seconds = PhaseSeconds{36, 13, 0.5, 0.3};
  return r;
}

Result search() {
  Result r = core();
  auto& s = r.as<SearchResult>();
  s.runs.push_back({8362, 8000, 0.6, 0.55, 0.01, 4, true, 10.5, 1e-6});
  s.runs.push_back({16000, 15000, 0.3, 0.28, 0.02, 8, false, 11.5, 2e-6});
  SearchEstimate e;
  e.resolution_limited = false;
  e.qdstar = 1.2e4;
  e.qdstar_uncertainty = 300;
  e.q_rd_star = 1.1e4;
  e.q_rd_star_uncertainty = 280;
  e.qdstar_log_fit = 1.19e4;
  e.target_mass = 1.1e16;
  e.ls12_qdstar_c1_9 = 5652.46;
  e.ls12_qdstar_c5 = 8362.42;
  e.runs = 2;
  s.estimate = e;
  s.seconds = PhaseSeconds{17, 45, 9, 5};
  return r;
}

Result back(const Result& r) { return json(r).get<Result>(); }

TEST(ResultsJson, CollisionLayout) {
  const json j = collision();
  EXPECT_EQ(j.at("ok"), true);
  EXPECT_FALSE(j.contains("error"));
  EXPECT_EQ(j.at("steps"), 120);
  EXPECT_EQ(j.at("particles"), 800);
  EXPECT_DOUBLE_EQ(j.at("largest_remnant_mass_fraction").get<double>(), 0.9);
  EXPECT_DOUBLE_EQ(j.at("specific_impact_energy").get<double>(), 1.2e4);
  // Counts and flags stay numbers (1.0, 7.0), as the summaries always had them.
  EXPECT_TRUE(j.at("fragments").is_number_float());
  EXPECT_EQ(j.at("largest_remnant_converged").get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j.at("metrics").at("peak_pressure").get<double>(), 2e10);
  EXPECT_DOUBLE_EQ(j.at("metrics").at("settle_seconds").get<double>(), 36);
  ASSERT_EQ(j.at("history").size(), 2u);
  EXPECT_EQ(j.at("history")[1].at("phase").get<double>(), 2.0);
  EXPECT_TRUE(j.at("history")[1].at("phase").is_number_float());
  EXPECT_EQ(j.at("history")[1].size(), 8u);
  EXPECT_EQ(j.at("physics").size(), 2u);
  EXPECT_FALSE(j.contains("runs"));
  EXPECT_FALSE(j.contains("l1"));
}

TEST(ResultsJson, CollisionRoundTrips) {
  const Result r = collision();
  const Result b = back(r);
  ASSERT_TRUE(std::holds_alternative<CollisionResult>(b.problem));
  EXPECT_TRUE(std::get<CollisionResult>(b.problem) == std::get<CollisionResult>(r.problem));
  EXPECT_EQ(b.steps, r.steps);
  EXPECT_EQ(b.physics, r.physics);
  EXPECT_EQ(json(b), json(r));
}

TEST(ResultsJson, FailedCollisionKeepsItsSamplesOnly) {
  Result r = collision();
  r.ok = false;
  r.error = "cancelled at t = 10 s";
  r.as<CollisionResult>().outcome.reset();
  r.as<CollisionResult>().seconds.reset();
  const json j = r;
  EXPECT_EQ(j.at("error"), "cancelled at t = 10 s");
  EXPECT_FALSE(j.contains("specific_impact_energy"));
  EXPECT_TRUE(j.at("metrics").empty());
  const Result b = back(r);
  ASSERT_TRUE(std::holds_alternative<CollisionResult>(b.problem));  // told by its samples
  EXPECT_TRUE(std::get<CollisionResult>(b.problem) == std::get<CollisionResult>(r.problem));
}

TEST(ResultsJson, SearchRoundTrips) {
  const Result r = search();
  const json j = r;
  EXPECT_DOUBLE_EQ(j.at("qdstar").get<double>(), 1.2e4);
  EXPECT_DOUBLE_EQ(j.at("metrics").at("ls12_qdstar_c1.9").get<double>(), 5652.46);
  EXPECT_EQ(j.at("metrics").at("runs").get<double>(), 2.0);
  ASSERT_EQ(j.at("runs").size(), 2u);
  EXPECT_EQ(j.at("runs")[1].at("ok").get<double>(), 0.0);
  EXPECT_EQ(j.at("runs")[1].size(), 9u);
  const Result b = back(r);
  ASSERT_TRUE(std::holds_alternative<SearchResult>(b.problem));
  EXPECT_TRUE(std::get<SearchResult>(b.problem) == std::get<SearchResult>(r.problem));
  EXPECT_EQ(json(b), j);
}

TEST(ResultsJson, NonFiniteNumbersAreNullAndReadBackAsNaN) {
  Result r = search();
  r.energy_relative_error = std::numeric_limits<double>::infinity();
  r.as<SearchResult>().runs[0].q = std::numeric_limits<double>::quiet_NaN();
  const json j = r;
  EXPECT_TRUE(j.at("energy_relative_error").is_null());
  EXPECT_TRUE(j.at("runs")[0].at("q").is_null());
  const Result b = back(r);
  EXPECT_TRUE(std::isnan(b.energy_relative_error));
  EXPECT_TRUE(std::isnan(std::get<SearchResult>(b.problem).runs[0].q));
}

TEST(ResultsJson, HydroSphereAndEvrardRoundTrip) {
  Result h = core();
  h.l1 = L1Error{0.01, 0.02, 0.03};
  auto& hy = h.as<HydroResult>();
  hy.boundary_work = 1.5;
  hy.neighbour_list_builds = 12;
  hy.shock_radius = 0.34;
  hy.shock_radius_exact = 0.35;
  h.provenance = {"resumed from a checkpoint at t = 0.1 (step 40)"};
  const json jh = h;
  EXPECT_DOUBLE_EQ(jh.at("l1").at("pressure").get<double>(), 0.03);
  EXPECT_EQ(jh.at("metrics").size(), 4u);  // the two always there, and the two shock radii
  // How the run went is apart from the results: the list builds (a resumed run rebuilds) and notes.
  EXPECT_EQ(jh.at("provenance").at("neighbour_list_builds").get<int>(), 12);
  EXPECT_EQ(jh.at("provenance").at("notes").size(), 1u);
  EXPECT_FALSE(jh.at("metrics").contains("peak_density"));
  const Result bh = back(h);
  EXPECT_TRUE(bh.l1 == h.l1);
  ASSERT_TRUE(std::holds_alternative<HydroResult>(bh.problem));
  EXPECT_TRUE(std::get<HydroResult>(bh.problem) == hy);
  EXPECT_EQ(bh.provenance, h.provenance);
  // A summary written before "provenance" (the builds among the metrics) still reads back.
  json old = jh;
  old.erase("provenance");
  old["metrics"]["neighbour_list_builds"] = 12;
  Result bo;
  from_json(old, bo);
  ASSERT_TRUE(std::holds_alternative<HydroResult>(bo.problem));
  EXPECT_EQ(std::get<HydroResult>(bo.problem).neighbour_list_builds, 12);

  Result s = core();
  auto& sp = s.as<SphereResult>();
  sp.rms_speed_over_escape = 0.008;
  sp.lifted_particles = 1;
  sp.escape_speed = 123;
  sp.central_pressure_model = 1.02e7;
  const Result bs = back(s);
  ASSERT_TRUE(std::holds_alternative<SphereResult>(bs.problem));
  EXPECT_TRUE(std::get<SphereResult>(bs.problem) == sp);

  Result e = core();
  auto& ev = e.as<EvrardResult>();
  ev.history = {{0, 0, 0.05, -0.66, -0.61}, {0.05, 0.01, 0.05, -0.67, -0.61}};
  ev.initial_total_energy = -0.61;
  ev.profiles = EvrardProfiles{0.8, 0.17, 0.35, 0.34};
  ev.reference_kinetic_max = 0.444;
  const json je = e;
  EXPECT_DOUBLE_EQ(je.at("profile_l1_v_r").get<double>(), 0.35);
  EXPECT_EQ(je.at("history")[0].size(), 5u);
  const Result be = back(e);
  ASSERT_TRUE(std::holds_alternative<EvrardResult>(be.problem));
  EXPECT_TRUE(std::get<EvrardResult>(be.problem) == ev);
}

TEST(ResultsJson, ReadsForeignJsonWithoutThrowing) {
  EXPECT_NO_THROW((void)json::parse(R"({"ok": "yes", "steps": "many", "runs": [1, {"q": "x"}], "metrics": 3})").get<Result>());
  EXPECT_NO_THROW((void)json::parse("[1, 2]").get<Result>());
  const Result empty = json::object().get<Result>();
  EXPECT_FALSE(empty.ok);
  EXPECT_TRUE(std::holds_alternative<std::monostate>(empty.problem));
}

}  // namespace
}  // namespace qdstar::results
