// qdstar server: a JSON document checked against a protobuf message's descriptor before protobuf's
// own parser reads it (convert.cpp's parse_scene_json), so that an unknown field, a misspelt enum
// value, a wrong JSON type or an out-of-range integer is reported with its full path ("solver.order"),
// what is allowed and, for a near miss, a suggestion. Errors are qdstar::InvalidInput.
#pragma once
#include <string>

#include <google/protobuf/descriptor.h>
#include <nlohmann/json.hpp>

namespace qdstar::server {

/// Checks object `j` against message `d`; `path` is the dotted path of `j` ("" for the root).
void check_json_message(const nlohmann::json& j, const google::protobuf::Descriptor* d, const std::string& path);

/// An enum's value names, for "allowed: ..." in errors ("AUTO, ON, OFF").
std::string allowed_values(const google::protobuf::EnumDescriptor* e);

}  // namespace qdstar::server
