// qdstar storage: summary.json, the one-file record of a finished (or failed) run.
//
// Keys: ok, error (when not ok or when the engine gave a reason), steps, wall_seconds (s), particles,
// t_end (time reached, s), energy_relative_error, final_snapshot (path, or null when none was
// written), l1 {density, velocity, pressure} (only when the engine compared against an exact
// solution), metrics (object of numbers), physics (array of strings), the scene kind's own fields,
// runs and history (results/results_json.hpp, the one mapping of sim::Result), scene (canonical JSON
// of the input), version (qdstar version). Non-finite numbers are written as null (JSON has no NaN).
#pragma once
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "sim/run.hpp"

namespace qdstar::storage {

/// Build the summary object. `scene` is the canonical scene JSON (any JSON value).
nlohmann::json make_summary(const sim::Result& result, const std::string& final_snapshot,
                            const nlohmann::json& scene, const std::string& version);

/// Write `summary` (pretty-printed) to `path` atomically. Throws std::runtime_error on failure.
void write_summary(const std::filesystem::path& path, const nlohmann::json& summary);

}  // namespace qdstar::storage
