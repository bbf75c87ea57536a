// qdstar server: `qdstard serve`: the gRPC service over the job manager, until SIGTERM or SIGINT
// (then a drain: stop accepting, checkpoint and requeue running jobs, end watch streams).
#pragma once
#include "jobs.hpp"

namespace qdstar::server {

/// Serve until a signal; returns the process exit code (0 after a clean drain, 1 if it cannot start).
int serve(const ServeConfig& config);

}  // namespace qdstar::server
