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

/// The engine scene of a stored scene (its canonical JSON, checked when it was submitted): read by
/// protobuf's own JSON parser, without the checks of parse_scene_json. `msg` (optional) receives the
/// message. Throws qdstar::InvalidInput when the text is not a scene (a damaged store).
scene::Scene stored_scene(const std::string& canonical, v1::Scene* msg = nullptr);

/// The inverse of to_engine for what the server builds itself (a Q_D* search's trial collisions):
/// fields equal to the engine's defaults are left unset, so to_engine(to_proto(c)) == c.
v1::Body to_proto(const scene::Body& b);
v1::Collision to_proto(const scene::Collision& c);

/// parse_scene_json + to_engine + scene::validate. `msg` (optional) receives the parsed message.
scene::Scene load_scene(std::string_view json, v1::Scene* msg = nullptr);

}  // namespace qdstar::server
