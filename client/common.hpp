// qdstar client: exit codes and the exceptions that carry them to main().
//   0 ok, 1 local I/O or internal error, 2 usage error (bad arguments, unreadable or invalid input
//   file), 3 server error (unreachable, or a gRPC status other than OK), 4 the job or sweep failed or
//   was cancelled.
#pragma once
#include <stdexcept>
#include <string>

namespace qdstar::client {

inline constexpr int kExitOk = 0;
inline constexpr int kExitIo = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitServer = 3;
inline constexpr int kExitJobFailed = 4;

/// Bad arguments or input files: exit code 2, message printed as "qdstar: MESSAGE".
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A local file could not be written (or another local failure): exit code 1.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// "table" (aligned text for people) or "json" (one JSON object per line).
enum class Format { kTable, kJson };

}  // namespace qdstar::client
