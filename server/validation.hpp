// qdstar server: what the job manager checks before anything is stored, and the errors it gives
// (an ApiError names the field as the user wrote it and the allowed range).
#pragma once
#include <string>

#include <google/protobuf/map.h>

#include "jobs.hpp"
#include "storage/store.hpp"

namespace qdstar::server {

/// INVALID_ARGUMENT naming `field`.
[[noreturn]] void invalid(const std::string& field, const std::string& why);

/// A job or sweep id: required, at most 64 characters (ids are "job-" or "sweep-" and 16 hex digits);
/// a longer one is refused without being quoted.
void check_id(const std::string& id);

/// Whether a listen address reaches this machine only: unix:PATH, localhost, 127.0.0.0/8, ::1
/// (with or without brackets and port). 0.0.0.0, [::] and any other host are not.
bool is_loopback_listen(const std::string& listen);

/// At most 1,024 bytes of `message` (cut at a character boundary, with how much was cut), so that a
/// status quoting a huge input never outgrows the reply.
std::string capped(const std::string& message);

/// The status code of a store error.
ApiError from_store(const storage::StoreError& e);

/// Runs `f`, turning store errors into ApiError.
template <class F>
auto guarded(F&& f) {
  try {
    return f();
  } catch (const storage::StoreError& e) {
    throw from_store(e);
  } catch (const std::invalid_argument& e) {
    throw ApiError{grpc::StatusCode::INVALID_ARGUMENT, e.what()};
  }
}

/// Idempotency key (<= 128 characters), priority in [-1000, 1000], at most 32 labels.
void check_key_priority_labels(const std::string& key, int priority,
                               const google::protobuf::Map<std::string, std::string>& labels);

}  // namespace qdstar::server
