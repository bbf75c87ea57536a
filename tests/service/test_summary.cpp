// Tests for server/storage/summary.cpp: summary.json contents.
#include "storage/summary.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

namespace qdstar::storage {
namespace {

namespace fs = std::filesystem;

sim::Result ok_result() {
  sim::Result r;
  r.ok = true;
  r.steps = 1234;
  r.wall_seconds = 1.5;
  r.particles = 800;
  r.t_end = 0.2;
  r.energy_relative_error = 3e-6;
  r.l1 = sim::L1Error{0.01, 0.02, 0.03};
  auto& h = r.as<results::HydroResult>();
  h.shock_radius = 0.34;
  h.shock_radius_exact = 0.35;
  r.physics = {"ideal gas", "GSPH order 2"};
  return r;
}

TEST(Summary, ContainsEveryKey) {
  const auto scene = nlohmann::json::parse(R"({"noh":{}})");
  const auto j = make_summary(ok_result(), "out/snapshot_0001.hdf5", scene, "0.1.0");
  EXPECT_EQ(j.at("ok"), true);
  EXPECT_FALSE(j.contains("error"));
  EXPECT_EQ(j.at("steps"), 1234);
  EXPECT_DOUBLE_EQ(j.at("wall_seconds").get<double>(), 1.5);
  EXPECT_EQ(j.at("particles"), 800);
  EXPECT_DOUBLE_EQ(j.at("t_end").get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(j.at("energy_relative_error").get<double>(), 3e-6);
  EXPECT_EQ(j.at("final_snapshot"), "out/snapshot_0001.hdf5");
  EXPECT_DOUBLE_EQ(j.at("l1").at("density").get<double>(), 0.01);
  EXPECT_DOUBLE_EQ(j.at("l1").at("velocity").get<double>(), 0.02);
  EXPECT_DOUBLE_EQ(j.at("l1").at("pressure").get<double>(), 0.03);
  EXPECT_DOUBLE_EQ(j.at("metrics").at("shock_radius").get<double>(), 0.34);
  EXPECT_EQ(j.at("physics"), nlohmann::json::array({"ideal gas", "GSPH order 2"}));
  EXPECT_EQ(j.at("scene"), scene);
  EXPECT_EQ(j.at("version"), "0.1.0");
}

TEST(Summary, FailedRunCarriesErrorAndNoL1) {
  sim::Result r;
  r.ok = false;
  r.error = "dt below dt_min at t = 0.1";
  r.energy_relative_error = std::numeric_limits<double>::quiet_NaN();
  const auto j = make_summary(r, "", nullptr, "0.1.0");
  EXPECT_EQ(j.at("ok"), false);
  EXPECT_EQ(j.at("error"), "dt below dt_min at t = 0.1");
  EXPECT_FALSE(j.contains("l1"));
  EXPECT_TRUE(j.at("final_snapshot").is_null());
  EXPECT_TRUE(j.at("energy_relative_error").is_null());  // JSON has no NaN
  EXPECT_TRUE(j.at("metrics").is_object());
  EXPECT_TRUE(j.at("physics").is_array());
}

TEST(Summary, WrittenFileParsesBack) {
  const fs::path dir = fs::temp_directory_path() / ("qdstar_summary_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto path = dir / "summary.json";
  const auto j = make_summary(ok_result(), "x.hdf5", nlohmann::json::object(), "0.1.0");
  write_summary(path, j);
  std::ifstream in(path);
  EXPECT_EQ(nlohmann::json::parse(in), j);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace qdstar::storage
