// qdstar server: checks of submitted jobs and sweeps (validation.hpp), and JobManager::check_scene.
#include "validation.hpp"

#include <algorithm>

#include "convert.hpp"
#include "core/error.hpp"
#include "records.hpp"
#include "scene/scene.hpp"

namespace qdstar::server {

namespace pb = google::protobuf;

[[noreturn]] void invalid(const std::string& field, const std::string& why) {
  throw ApiError{grpc::StatusCode::INVALID_ARGUMENT, field + ": " + why};
}

ApiError from_store(const storage::StoreError& e) {
  using C = storage::StoreError::Code;
  switch (e.code) {
    case C::kNotFound: return {grpc::StatusCode::NOT_FOUND, e.what()};
    case C::kAlreadyExists: return {grpc::StatusCode::ALREADY_EXISTS, e.what()};
    case C::kResourceExhausted: return {grpc::StatusCode::RESOURCE_EXHAUSTED, e.what()};
    case C::kFailedPrecondition: return {grpc::StatusCode::FAILED_PRECONDITION, e.what()};
    default: return {grpc::StatusCode::INTERNAL, e.what()};
  }
}

void check_id(const std::string& id) {
  if (id.empty()) invalid("id", "required");
  if (id.size() > 64) invalid("id", "at most 64 characters (got " + std::to_string(id.size()) + "; ids are job- or sweep- and 16 hex digits)");
}

bool is_loopback_listen(const std::string& listen) {
  if (listen.rfind("unix:", 0) == 0 || listen.rfind("unix-abstract:", 0) == 0) return true;
  std::string host = listen;
  if (host.rfind("dns:", 0) == 0 || host.rfind("ipv4:", 0) == 0 || host.rfind("ipv6:", 0) == 0) host = host.substr(host.find(':') + 1);
  if (!host.empty() && host[0] == '[') {
    const auto end = host.find(']');
    host = end == std::string::npos ? host : host.substr(1, end - 1);
  } else if (std::count(host.begin(), host.end(), ':') == 1) {
    host = host.substr(0, host.find(':'));
  }
  if (host == "localhost" || host == "::1") return true;
  // 127.a.b.c: four decimal parts, the first 127.
  int parts = 0, value = -1;
  bool first127 = false;
  for (std::size_t i = 0; i <= host.size(); ++i) {
    if (i == host.size() || host[i] == '.') {
      if (value < 0 || value > 255) return false;
      if (parts == 0) first127 = value == 127;
      ++parts;
      value = -1;
    } else if (host[i] >= '0' && host[i] <= '9') {
      value = (value < 0 ? 0 : value * 10) + (host[i] - '0');
      if (value > 255) return false;
    } else {
      return false;
    }
  }
  return parts == 4 && first127;
}

std::string capped(const std::string& message) {
  constexpr std::size_t kMax = 1024;
  if (message.size() <= kMax) return message;
  std::size_t cut = kMax;
  while (cut > 0 && (static_cast<unsigned char>(message[cut]) & 0xc0) == 0x80) --cut;  // not inside a UTF-8 sequence
  return message.substr(0, cut) + "... (" + std::to_string(message.size() - cut) + " more bytes)";
}

void check_key_priority_labels(const std::string& key, int priority,
                               const pb::Map<std::string, std::string>& labels) {
  if (key.size() > 128) invalid("idempotency_key", "at most 128 characters (got " + std::to_string(key.size()) + ")");
  if (priority < -1000 || priority > 1000) invalid("priority", "must be in [-1000, 1000] (got " + std::to_string(priority) + ")");
  if (labels.size() > 32) invalid("labels", "at most 32 labels (got " + std::to_string(labels.size()) + ")");
  for (const auto& [k, v] : labels) {
    if (k.empty() || k.size() > 64) invalid("labels", "keys must have 1 to 64 characters (got \"" + k.substr(0, 80) + "\")");
    if (v.size() > 256) invalid("labels[" + k + "]", "values have at most 256 characters (got " + std::to_string(v.size()) + ")");
  }
}

void JobManager::check_scene(const v1::Scene& scene, const std::string& field) const {
  const std::string pre = field.empty() ? "" : field + ".";
  if (scene.problem_case() == v1::Scene::PROBLEM_NOT_SET) invalid(field, "a scene needs exactly one problem (shock_tube, collision, qdstar, ...)");
  if (scene.name().size() > 256) invalid(pre + "name", "at most 256 characters (got " + std::to_string(scene.name().size()) + ")");
  try {
    scene::validate(to_engine(scene));
  } catch (const InvalidInput& e) {
    invalid(field.empty() ? e.field() : field + "." + e.field(), std::string(e.what()).substr(e.field().size() + 2));
  }
  const auto n = scene_particles(scene);
  if (n > cfg_.max_particles) {
    const std::string kind = scene_kind(scene);
    const std::string where = kind == "collision" || kind == "qdstar" ? kind + ".target.particles"
                              : kind == "sphere"                      ? "sphere.body.particles"
                                                                      : kind + ".particles";
    throw ApiError{grpc::StatusCode::RESOURCE_EXHAUSTED,
                   pre + where + ": the scene needs about " + std::to_string(n) + " particles; this server allows at most " +
                       std::to_string(cfg_.max_particles) + " per job (--max-particles)"};
  }
}

}  // namespace qdstar::server
