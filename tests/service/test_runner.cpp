// Tests for server/runner.cpp: a tiny scene run end to end into a directory. Works against whatever
// the engine returns: the files must agree with the Result either way.
#include "runner.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "convert.hpp"

namespace qdstar::server {
namespace {

namespace fs = std::filesystem;

TEST(Runner, OutputsAgreeWithTheResult) {
  const fs::path dir = fs::temp_directory_path() / ("qdstar_runner_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const char* json = R"({"name": "tiny", "dimension": 1, "t_end": 0.01, "snapshots": 2,
      "shock_tube": {"left": {"density": 1, "velocity": 0, "pressure": 1},
                     "right": {"density": 0.125, "velocity": 0, "pressure": 0.1}, "particles": 64}})";
  v1::Scene msg;
  const auto scene = load_scene(json, &msg);
  const auto outcome = run_scene(scene, {dir, "tiny", canonical_json(msg)});

  ASSERT_EQ(outcome.summary, dir / "summary.json");
  std::ifstream in(outcome.summary);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j.at("ok").get<bool>(), outcome.result.ok);
  EXPECT_EQ(j.at("scene"), nlohmann::json::parse(canonical_json(msg)));
  EXPECT_EQ(j.at("steps").get<long long>(), outcome.result.steps);
  if (outcome.result.ok) {
    EXPECT_EQ(outcome.exit_code, kExitOk);
    ASSERT_FALSE(outcome.final_snapshot.empty());
    EXPECT_TRUE(fs::exists(outcome.final_snapshot));
    EXPECT_EQ(j.at("final_snapshot").get<std::string>(), outcome.final_snapshot.string());
    EXPECT_TRUE(fs::exists(dir / "snapshot_0000.hdf5"));
    EXPECT_TRUE(fs::exists(dir / "snapshots.xdmf"));
  } else {
    EXPECT_EQ(outcome.exit_code, kExitJobFailed);
    EXPECT_FALSE(j.at("error").get<std::string>().empty());
  }
  fs::remove_all(dir);
}

TEST(Runner, UncreatableOutputDirectoryIsAnIoError) {
  const fs::path file = fs::temp_directory_path() / ("qdstar_runner_file_" + std::to_string(::getpid()));
  std::ofstream(file) << "x";
  const auto scene = load_scene(R"({"noh": {"particles": 16}, "dimension": 2})");
  const auto outcome = run_scene(scene, {file / "sub", "x", "{}"});
  EXPECT_EQ(outcome.exit_code, kExitIo);
  EXPECT_FALSE(outcome.result.ok);
  EXPECT_NE(outcome.result.error.find("cannot create output directory"), std::string::npos);
  fs::remove(file);
}

}  // namespace
}  // namespace qdstar::server
