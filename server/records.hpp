// qdstar server: stored records (storage/store.hpp) <-> service messages (service.proto), and the
// facts the service derives from a scene (kind, particle count, canonical JSON, hash).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "qdstar/v1/service.pb.h"
#include "storage/store.hpp"

namespace qdstar::server {

/// The scene's problem as written in JSON ("collision", "qdstar", "shock_tube", ...); "" if none.
std::string scene_kind(const v1::Scene& scene);
/// Particles a scene asks for (collisions: target plus impactor; searches: the target and its
/// largest likely impactor; grids: the count per axis to the power of the dimension).
std::int64_t scene_particles(const v1::Scene& scene);

/// Job record -> message. `summary`: include the summary Struct; `events`: appended when given.
v1::Job to_proto(const storage::JobRecord& job, bool summary, const std::vector<storage::EventRecord>* events = nullptr);
v1::Sweep to_proto(const storage::SweepRecord& sweep, const std::vector<storage::JobRecord>& jobs);

/// Progress message <-> the JSON kept in the store.
std::string progress_to_json(const v1::Progress& p);
v1::Progress progress_from_json(const std::string& json);

/// State name <-> enum (names as in storage: "QUEUED", ...).
v1::State state_of(const std::string& name);
std::string state_name(v1::State s);

}  // namespace qdstar::server
