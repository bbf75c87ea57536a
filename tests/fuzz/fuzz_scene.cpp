// Fuzz target for the scene front door: bytes -> parse_scene_json -> to_engine -> scene::validate,
// canonical_json, scene_kind and scene_particles (server/convert.cpp, server/records.cpp), as the
// service and `qdstard run` see a user's scene. qdstar::InvalidInput is the expected way to refuse
// an input; any other exception, a crash, a sanitizer report, a hang or a broken invariant is a
// finding (reported on stderr, then abort(), which libFuzzer and the replay driver both catch).
//
// Invariants checked on every input the parser takes:
//  - canonical_json() does not throw, and its output parses again to the same canonical JSON
//    (idempotence), with the same kind, particle count and validation verdict;
//  - to_engine() and scene::validate() throw nothing but InvalidInput, whose field is not empty;
//  - an accepted scene has a kind and a particle count >= 0, and load_scene() of its canonical
//    JSON accepts it too.
//
// Entry points: LLVMFuzzerTestOneInput (libFuzzer's), which calls check_scene_input(); the replay
// driver (fuzz_main.cpp) calls LLVMFuzzerTestOneInput and then check_scene_input() again for its
// tally of verdicts.
#include <google/protobuf/message.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

#include "convert.hpp"
#include "core/error.hpp"
#include "records.hpp"
#include "scene/scene.hpp"

namespace qdstar::fuzz {

/// How far an input got: refused by the parser, by to_engine/validate, or accepted.
enum class Verdict { kRefusedByParser = 0, kRefusedByValidation = 1, kAccepted = 2 };

Verdict check_scene_input(std::string_view input);

namespace {

namespace pb = google::protobuf;

/// The input, printable: control and non-ASCII bytes as \xNN, at most `limit` bytes.
std::string printable(std::string_view s, std::size_t limit = 2000) {
  std::string out;
  for (std::size_t i = 0; i < s.size() && i < limit; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out.push_back(static_cast<char>(c));
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  if (s.size() > limit) out += "... (" + std::to_string(s.size()) + " bytes)";
  return out;
}

[[noreturn]] void finding(const std::string& what, std::string_view input) {
  std::fprintf(stderr, "\n==fuzz_scene== FINDING: %s\n==fuzz_scene== input (%zu bytes): %s\n", what.c_str(), input.size(),
               printable(input).c_str());
  std::fflush(stderr);
  std::abort();
}

/// Validation verdict of a parsed scene: "" accepted, else the field the InvalidInput names.
std::string validation_error(const v1::Scene& msg, std::string_view input, const char* stage) {
  try {
    scene::validate(server::to_engine(msg));
    return "";
  } catch (const InvalidInput& e) {
    if (e.field().empty()) finding(std::string(stage) + ": InvalidInput without a field: " + e.what(), input);
    return e.field();
  }
}

/// `m` with every double -0.0 made +0.0 (an implicit-presence field then reads as unset).
void zero_negative_zeros(pb::Message& m) {
  const pb::Reflection* r = m.GetReflection();
  std::vector<const pb::FieldDescriptor*> fields;
  r->ListFields(m, &fields);
  for (const auto* f : fields) {
    if (f->is_repeated()) {
      for (int i = 0; i < r->FieldSize(m, f); ++i) {
        if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) zero_negative_zeros(*r->MutableRepeatedMessage(&m, f, i));
        else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_DOUBLE && std::signbit(r->GetRepeatedDouble(m, f, i)) &&
                 r->GetRepeatedDouble(m, f, i) == 0)
          r->SetRepeatedDouble(&m, f, i, 0.0);
      }
    } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      zero_negative_zeros(*r->MutableMessage(&m, f));
    } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_DOUBLE && r->GetDouble(m, f) == 0 && std::signbit(r->GetDouble(m, f))) {
      r->SetDouble(&m, f, 0.0);
    }
  }
}

/// Known and reported: an empty JSON key ({"": 1}) is refused as an unknown field whose path is the
/// empty key itself (field "", message ": unknown field; ..."). Not a finding; any other refusal
/// without a field is.
bool empty_key_refusal(const InvalidInput& e) {
  return e.field().empty() && std::string_view(e.what()).rfind(": unknown field", 0) == 0;
}

Verdict check(std::string_view input) {
  v1::Scene msg;
  try {
    msg = server::parse_scene_json(input);
  } catch (const InvalidInput& e) {
    if (e.field().empty() && !empty_key_refusal(e))
      finding(std::string("parse_scene_json: InvalidInput without a field: ") + e.what(), input);
    return Verdict::kRefusedByParser;
  }

  // The parser took it: everything the server derives from a stored scene must work on it.
  const std::string canon = server::canonical_json(msg);
  const std::string kind = server::scene_kind(msg);
  const std::string error = validation_error(msg, input, "to_engine/validate");

  v1::Scene again;
  try {
    again = server::parse_scene_json(canon);
  } catch (const InvalidInput& e) {
    finding(std::string("canonical JSON is refused by parse_scene_json: ") + e.what() + "\ncanonical: " + printable(canon), input);
  }
  const std::string canon2 = server::canonical_json(again);
  // Known and reported: a double -0.0 prints as -0, which protobuf's JSON parser reads back as +0,
  // so canonical_json reaches its fixed point one round trip later. Anything else is a finding.
  v1::Scene positive = msg;
  zero_negative_zeros(positive);
  if (canon2 != canon && canon2 != server::canonical_json(positive))
    finding("canonical_json is not idempotent:\n  first:  " + printable(canon) + "\n  second: " + printable(canon2), input);
  if (canon2 != canon) {
    const std::string canon3 = server::canonical_json(server::parse_scene_json(canon2));
    if (canon3 != canon2)
      finding("canonical_json is not idempotent after -0 became 0:\n  second: " + printable(canon2) + "\n  third:  " +
                  printable(canon3), input);
  }
  if (server::scene_kind(again) != kind) finding("scene_kind changed across the canonical round trip", input);
  const std::string error2 = validation_error(again, input, "to_engine/validate (canonical)");
  if (error2 != error)
    finding("validation verdict changed across the canonical round trip:\n  first:  " + (error.empty() ? "accepted" : error) +
                "\n  second: " + (error2.empty() ? "accepted" : error2), input);

  if (!error.empty()) return Verdict::kRefusedByValidation;

  // Accepted: what the job manager stores for it.
  if (kind.empty()) finding("an accepted scene has no kind", input);
  const std::int64_t n = server::scene_particles(msg);
  if (n < 0) finding("an accepted scene has a negative particle count " + std::to_string(n), input);
  if (server::scene_particles(again) != n) finding("scene_particles changed across the canonical round trip", input);
  try {
    (void)server::load_scene(canon);
  } catch (const InvalidInput& e) {
    finding(std::string("load_scene refuses the canonical JSON of an accepted scene: ") + e.what(), input);
  }
  return Verdict::kAccepted;
}

}  // namespace

Verdict check_scene_input(std::string_view input) {
  try {
    return check(input);
  } catch (const std::exception& e) {
    finding(std::string("unexpected exception: ") + e.what(), input);
  } catch (...) {
    finding("unexpected exception of an unknown type", input);
  }
}

}  // namespace qdstar::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)qdstar::fuzz::check_scene_input(std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
