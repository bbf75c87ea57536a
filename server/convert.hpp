// qdstar server: the one place where proto messages (proto/qdstar/v1/scene.proto) become engine types
// (engine/scene/scene.hpp). Everything the user writes passes through here; errors are
// qdstar::InvalidInput naming the field as the user wrote it (e.g. "solver.order").
#pragma once
#include <string>
#include <string_view>

#include "qdstar/v1/scene.pb.h"
#include "scene/scene.hpp"

namespace qdstar::server {

/// Parse a scene from its proto3 JSON form. Unknown fields, enum names that do not exist, values of
/// the wrong JSON type and two problems at once are rejected with the field's path and what is
/// allowed. Throws qdstar::InvalidInput.
v1::Scene parse_scene_json(std::string_view json);

/// Map a proto scene onto the engine scene. Omitted optional fields and *_UNSPECIFIED enums keep
/// the engine defaults. Throws qdstar::InvalidInput (no problem set, unknown enum number). Does not
/// range-check: that is qdstar::scene::validate().
scene::Scene to_engine(const v1::Scene& msg);

/// Canonical JSON of a scene: proto field names, field-number order, no whitespace, only the fields
/// that were set. Equal scenes as written give equal strings.
std::string canonical_json(const v1::Scene& msg);

/// parse_scene_json + to_engine + scene::validate. `msg` (optional) receives the parsed message.
scene::Scene load_scene(std::string_view json, v1::Scene* msg = nullptr);

}  // namespace qdstar::server
