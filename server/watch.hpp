// qdstar server: watch streams on gRPC's callback API. A stream waiting for its job's next change
// holds no thread: one thread (the pump) wakes at each change of the hub, at least every 250 ms, and
// starts the write of every stream whose job changed. An update goes out at most four times a
// second per stream, with the latest state (a slow reader skips intermediate states and never holds
// a job back). A stream ends OK at its job's (sweep's) final state, CANCELLED when the watcher goes,
// UNAVAILABLE when the server drains, and UNAUTHENTICATED once its token is revoked (checked at
// each read of the store).
#pragma once
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include <grpcpp/grpcpp.h>

#include "jobs.hpp"
#include "limits.hpp"
#include "qdstar/v1/service.pb.h"

namespace qdstar::server {

class StreamBase;

class WatchPump {
 public:
  /// `who(ctx, opening)` finds the caller of a stream's context: opening (the stream's first call)
  /// counts against the caller's call rate, the checks of the token at later reads do not.
  using Who = std::function<Caller(const grpc::CallbackServerContext*, bool opening)>;
  WatchPump(JobManager& m, Who who, StreamSlots& slots);
  ~WatchPump();
  WatchPump(const WatchPump&) = delete;
  WatchPump& operator=(const WatchPump&) = delete;

  /// The reactor of a new stream (it owns itself until gRPC calls its OnDone).
  grpc::ServerWriteReactor<v1::JobUpdate>* watch_job(grpc::CallbackServerContext* ctx, const std::string& id);
  grpc::ServerWriteReactor<v1::SweepUpdate>* watch_sweep(grpc::CallbackServerContext* ctx, const std::string& id);
  /// Join the pump thread (after the gRPC server has shut down: no stream is left).
  void stop();
  std::size_t open() const;  ///< streams registered now
  /// A stream's own use: it is held from its start until its OnDone (then it is gone).
  void add(std::shared_ptr<StreamBase> s);
  void remove(const StreamBase* s);

 private:
  void loop();

  JobManager& m_;
  Who who_;
  StreamSlots& slots_;
  mutable std::mutex mu_;
  std::set<std::shared_ptr<StreamBase>> streams_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace qdstar::server
