// qdstar: the exit codes of both programs, qdstar (the client) and qdstard (the server and runner).
// One table, documented in docs/api.md ("Exit codes"): a code means the same in both.
#pragma once

namespace qdstar::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitIo = 1;            ///< local I/O or internal error
inline constexpr int kExitUsage = 2;         ///< bad arguments, unreadable or invalid input (scene) file
inline constexpr int kExitServer = 3;        ///< qdstar: server unreachable, or a gRPC status other than OK
inline constexpr int kExitJobFailed = 4;     ///< the job or sweep (or qdstard run's scene) failed or was cancelled
inline constexpr int kExitInterrupted = 130; ///< qdstard: stopped by SIGINT/SIGTERM

}  // namespace qdstar::cli
