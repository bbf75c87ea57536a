// qdstar storage: the error of the job store and its SQLite wrapper, with the code a caller maps to
// a status (server/service.cpp maps it to a gRPC status).
#pragma once
#include <stdexcept>
#include <string>

namespace qdstar::storage {

/// Errors a caller maps to status codes.
struct StoreError : std::runtime_error {
  enum class Code { kNotFound, kAlreadyExists, kResourceExhausted, kFailedPrecondition, kInternal };
  StoreError(Code c, const std::string& what) : std::runtime_error(what), code(c) {}
  Code code;
};

}  // namespace qdstar::storage
