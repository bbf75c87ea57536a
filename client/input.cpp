// qdstar client: JSON input (scenes, sweep requests: proto3 JSON with unknown fields named) and the
// small parsers of command-line values (labels, lengths, states). Declared in output.hpp.
#include <google/protobuf/descriptor.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "common.hpp"
#include "output.hpp"

namespace qdstar::client {
namespace {

namespace pb = google::protobuf;

std::string join_path(const std::string& path, const std::string& name) {
  return path.empty() ? name : path + "." + name;
}

/// The first field in `j` that `d` lacks (recursively), described; "" when every field is known.
std::string find_unknown_field(const nlohmann::json& j, const pb::Descriptor* d, const std::string& path) {
  if (!j.is_object() || d->well_known_type() != pb::Descriptor::WELLKNOWNTYPE_UNSPECIFIED) return "";
  for (const auto& [key, value] : j.items()) {
    const pb::FieldDescriptor* f = d->FindFieldByName(key);
    if (f == nullptr) f = d->FindFieldByCamelcaseName(key);  // the JSON name (lowerCamelCase)
    const std::string here = join_path(path, key);
    if (f == nullptr) {
      std::string names;
      for (int i = 0; i < d->field_count(); ++i) names += (i ? ", " : "") + d->field(i)->name();
      return here + ": unknown field (" + d->full_name() + " has " + names + ")";
    }
    if (f->cpp_type() != pb::FieldDescriptor::CPPTYPE_MESSAGE) continue;
    std::string found;
    if (f->is_map()) {
      const pb::FieldDescriptor* v = f->message_type()->map_value();
      if (v->cpp_type() != pb::FieldDescriptor::CPPTYPE_MESSAGE || !value.is_object()) continue;
      for (const auto& [k, item] : value.items()) {
        if (found.empty()) found = find_unknown_field(item, v->message_type(), here + "[" + k + "]");
      }
    } else if (f->is_repeated() && value.is_array()) {
      for (std::size_t i = 0; i < value.size() && found.empty(); ++i) {
        found = find_unknown_field(value[i], f->message_type(), here + "[" + std::to_string(i) + "]");
      }
    } else {
      found = find_unknown_field(value, f->message_type(), here);
    }
    if (!found.empty()) return found;
  }
  return "";
}

}  // namespace

std::string read_input_file(const std::string& path) {
  std::ifstream file;
  if (path != "-") {
    file.open(path, std::ios::binary);
    if (!file) throw UsageError("cannot read " + path);
  }
  std::istream& in = path == "-" ? std::cin : file;
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw UsageError("cannot read " + path);
  return ss.str();
}

void parse_json_message(std::string_view text, pb::Message& msg, const std::string& what) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    std::string why = e.what();  // "[json.exception.parse_error.101] parse error at line 1, column 8: ..."
    if (const auto p = why.find("] "); p != std::string::npos) why = why.substr(p + 2);
    throw UsageError(what + ": not valid JSON: " + why);
  }
  if (!j.is_object()) throw UsageError(what + ": expected a JSON object");
  if (const std::string unknown = find_unknown_field(j, msg.GetDescriptor(), ""); !unknown.empty()) {
    throw UsageError(what + ": " + unknown);
  }
  pb::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = pb::util::JsonStringToMessage(std::string(text), &msg, options);
  if (!status.ok()) throw UsageError(what + ": " + std::string(status.message()));
}

std::map<std::string, std::string> parse_labels(const std::vector<std::string>& labels) {
  std::map<std::string, std::string> out;
  for (const auto& l : labels) {
    const auto eq = l.find('=');
    if (eq == std::string::npos || eq == 0) throw UsageError("--label expects KEY=VALUE, got '" + l + "'");
    out[l.substr(0, eq)] = l.substr(eq + 1);
  }
  return out;
}

double parse_length(std::string_view text, const std::string& option) {
  const auto bad = [&] {
    return UsageError(option + ": '" + std::string(text) + "' is not a length (a number of m, or with m or km: 10km)");
  };
  const auto is_space = [](char c) { return c == ' ' || c == '\t'; };
  while (!text.empty() && is_space(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_space(text.back())) text.remove_suffix(1);
  double scale = 1;  // m
  if (text.size() > 2 && text.ends_with("km")) {
    scale = 1e3;
    text.remove_suffix(2);
  } else if (text.size() > 1 && text.ends_with("m")) {
    text.remove_suffix(1);
  }
  while (!text.empty() && is_space(text.back())) text.remove_suffix(1);
  double v = 0;
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || p != end) throw bad();
  const double m = v * scale;
  if (!(m > 0) || !std::isfinite(m)) throw UsageError(option + ": " + std::string(text) + " must be > 0");
  return m;
}

v1::State parse_state(std::string_view name) {
  std::string upper(name);
  for (auto& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  v1::State state = v1::STATE_UNSPECIFIED;
  if (!v1::State_Parse(upper, &state) || state == v1::STATE_UNSPECIFIED) {
    throw UsageError("unknown state '" + std::string(name) + "' (QUEUED, RUNNING, COMPLETED, FAILED, CANCELLED)");
  }
  return state;
}

}  // namespace qdstar::client
