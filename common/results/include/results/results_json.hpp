// qdstar: the one JSON mapping of results::Result (summary.json and the store; see
// server/storage/summary.hpp for the file around it). Layout: the common core at the top level (ok,
// error, steps, wall_seconds, particles, t_end, energy_relative_error, l1 {density, velocity,
// pressure}, physics), the scene's own fields at the top level too, its metrics in "metrics", a search's
// runs in "runs" and a body scene's samples in "history" (arrays of objects). Non-finite numbers are
// written as null and read back as NaN; keys that are absent are read as NaN (numbers) or left at their
// defaults. Counts and flags of the scene parts are written as numbers, as the summaries always had them.
#pragma once
#include <nlohmann/json.hpp>

#include "results/results.hpp"

namespace qdstar::results {

/// `j` becomes the summary object of `r` (without final_snapshot, scene and version).
void to_json(nlohmann::json& j, const Result& r);
/// The inverse of to_json; the kind of scene is told by its keys (a collision's outcome or samples, a
/// search's runs or estimate, a sphere's or an Evrard collapse's fields, a hydro scene's metrics).
/// Never throws for missing or mistyped keys.
void from_json(const nlohmann::json& j, Result& r);

void to_json(nlohmann::json& j, const TrialRecord& t);
void from_json(const nlohmann::json& j, TrialRecord& t);
void to_json(nlohmann::json& j, const CollisionSample& s);
void from_json(const nlohmann::json& j, CollisionSample& s);
void to_json(nlohmann::json& j, const EnergySample& s);
void from_json(const nlohmann::json& j, EnergySample& s);

}  // namespace qdstar::results
