// qdstar client: exit codes (the table shared with qdstard, common/cli/exit_codes.hpp: 0 ok, 1 local
// I/O or internal error, 2 usage error, 3 server error, 4 the job or sweep failed or was cancelled)
// and the exceptions that carry them to main().
#pragma once
#include <stdexcept>
#include <string>

#include "cli/exit_codes.hpp"

namespace qdstar::client {

using cli::kExitIo;
using cli::kExitJobFailed;
using cli::kExitOk;
using cli::kExitServer;
using cli::kExitUsage;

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
