// qdstar server: a scene's JSON checked against the message descriptors (see json_check.hpp).
#include "json_check.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <vector>

#include "core/error.hpp"

namespace qdstar::server {
namespace {

namespace pb = google::protobuf;
using nlohmann::json;

std::string join(const std::string& path, const std::string& name) { return path.empty() ? name : path + "." + name; }

std::string list(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

/// Levenshtein distance, for "did you mean" hints.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + cost});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string suggestion(const std::string& got, const std::vector<std::string>& names) {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, got.size() / 3) + 1;
  for (const auto& n : names) {
    const std::size_t d = edit_distance(lower(got), lower(n));
    if (d < best_d) {
      best_d = d;
      best = n;
    }
  }
  return best.empty() ? "" : " (did you mean \"" + best + "\"?)";
}

std::vector<std::string> field_names(const pb::Descriptor* d) {
  std::vector<std::string> names;
  for (int i = 0; i < d->field_count(); ++i) names.push_back(d->field(i)->name());
  return names;
}

/// Enum value names users may write (the *_UNSPECIFIED placeholder is accepted but not advertised).
std::vector<std::string> enum_names(const pb::EnumDescriptor* e) {
  std::vector<std::string> names;
  for (int i = 0; i < e->value_count(); ++i) {
    if (e->value(i)->number() != 0) names.push_back(e->value(i)->name());
  }
  return names;
}

const pb::FieldDescriptor* find_field(const pb::Descriptor* d, const std::string& key) {
  for (int i = 0; i < d->field_count(); ++i) {
    const auto* f = d->field(i);
    if (f->name() == key || f->json_name() == key) return f;
  }
  return nullptr;
}

const char* json_type(const json& v) {
  if (v.is_object()) return "an object";
  if (v.is_array()) return "an array";
  if (v.is_string()) return "a string";
  if (v.is_boolean()) return "a boolean";
  if (v.is_number_float()) return "a fractional number";
  if (v.is_number()) return "a number";
  return "null";
}

void check_message(const json& j, const pb::Descriptor* d, const std::string& path);

void check_integer(const json& v, const std::string& path, double lo, double hi, const char* what) {
  if (v.is_string()) return;  // proto3 JSON allows quoted integers; protobuf's parser checks them
  bool ok = false;
  if (v.is_number_unsigned()) {
    ok = static_cast<double>(v.get<std::uint64_t>()) <= hi;
  } else if (v.is_number_integer()) {
    const auto x = static_cast<double>(v.get<std::int64_t>());
    ok = x >= lo && x <= hi;
  } else if (v.is_number_float()) {
    const double x = v.get<double>();
    ok = std::isfinite(x) && x == std::floor(x) && x >= lo && x <= hi;
  }
  if (!ok) {
    throw InvalidInput(path, std::string("expected ") + what + ", got " +
                                 (v.is_number() ? v.dump() : std::string(json_type(v))));
  }
}

void check_value(const json& v, const pb::FieldDescriptor* f, const std::string& path) {
  using F = pb::FieldDescriptor;
  switch (f->cpp_type()) {
    case F::CPPTYPE_MESSAGE:
      // Well-known types (Timestamp, Struct, wrappers) have their own JSON forms: protobuf checks them.
      if (f->message_type()->file()->package() == "google.protobuf") return;
      check_message(v, f->message_type(), path);
      return;
    case F::CPPTYPE_ENUM: {
      if (v.is_string()) {
        const auto name = v.get<std::string>();
        if (f->enum_type()->FindValueByName(name) == nullptr) {
          const auto names = enum_names(f->enum_type());
          throw InvalidInput(path, "unknown value \"" + name + "\"" + suggestion(name, names) + "; allowed: " +
                                       list(names));
        }
        return;
      }
      check_integer(v, path, std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max(),
                    ("one of " + list(enum_names(f->enum_type()))).c_str());
      return;
    }
    case F::CPPTYPE_INT32:
      check_integer(v, path, std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max(),
                    "an integer in [-2147483648, 2147483647]");
      return;
    case F::CPPTYPE_UINT32:
      check_integer(v, path, 0, std::numeric_limits<std::uint32_t>::max(), "an integer in [0, 4294967295]");
      return;
    case F::CPPTYPE_INT64:
    case F::CPPTYPE_UINT64:
      check_integer(v, path, -9.2e18, 1.8e19, "an integer");
      return;
    case F::CPPTYPE_DOUBLE:
    case F::CPPTYPE_FLOAT:
      if (v.is_string()) {  // proto3 JSON allows "NaN", "Infinity", "-Infinity" and quoted numbers
        const auto text = v.get<std::string>();
        char* end = nullptr;
        if (text == "NaN" || text == "Infinity" || text == "-Infinity") return;
        std::strtod(text.c_str(), &end);
        if (!text.empty() && end == text.c_str() + text.size()) return;
        throw InvalidInput(path, "expected a number, got \"" + text + "\"");
      }
      if (!v.is_number()) throw InvalidInput(path, std::string("expected a number, got ") + json_type(v));
      return;
    case F::CPPTYPE_BOOL:
      if (!v.is_boolean()) throw InvalidInput(path, std::string("expected true or false, got ") + json_type(v));
      return;
    case F::CPPTYPE_STRING:
      if (!v.is_string()) throw InvalidInput(path, std::string("expected a string, got ") + json_type(v));
      return;
  }
}

void check_message(const json& j, const pb::Descriptor* d, const std::string& path) {
  if (!j.is_object()) {
    throw InvalidInput(path.empty() ? "scene" : path, std::string("expected an object, got ") + json_type(j));
  }
  std::vector<const pb::FieldDescriptor*> oneof_seen;
  for (const auto& [key, value] : j.items()) {
    const pb::FieldDescriptor* f = find_field(d, key);
    if (f == nullptr) {
      const auto names = field_names(d);
      throw InvalidInput(join(path, key), "unknown field" + suggestion(key, names) + "; allowed in " +
                                              (path.empty() ? std::string("the scene") : path) + ": " + list(names));
    }
    const std::string fpath = join(path, f->name());
    if (value.is_null()) continue;  // proto3 JSON: null means "not set"
    if (const auto* oneof = f->real_containing_oneof()) {
      for (const auto* other : oneof_seen) {
        if (other->real_containing_oneof() == oneof) {
          throw InvalidInput(fpath, "only one " + oneof->name() + " may be given, and " + join(path, other->name()) +
                                        " is given too");
        }
      }
      oneof_seen.push_back(f);
    }
    if (f->is_map()) {
      if (!value.is_object()) throw InvalidInput(fpath, std::string("expected an object, got ") + json_type(value));
      const auto* value_field = f->message_type()->map_value();
      for (const auto& [k, item] : value.items()) check_value(item, value_field, fpath + "[\"" + k + "\"]");
    } else if (f->is_repeated()) {
      if (!value.is_array()) throw InvalidInput(fpath, std::string("expected an array, got ") + json_type(value));
      for (std::size_t i = 0; i < value.size(); ++i) check_value(value[i], f, fpath + "[" + std::to_string(i) + "]");
    } else {
      check_value(value, f, fpath);
    }
  }
}

// ---- proto -> engine -----------------------------------------------------------------------------

}  // namespace

void check_json_message(const json& j, const pb::Descriptor* d, const std::string& path) { check_message(j, d, path); }

std::string allowed_values(const pb::EnumDescriptor* e) { return list(enum_names(e)); }

}  // namespace qdstar::server
