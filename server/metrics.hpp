// qdstar server: Prometheus metrics of `qdstard serve --metrics-listen ADDR`, in the text exposition
// format (version 0.0.4) on http://ADDR/metrics, served by civetweb on its own threads. Counters and
// histograms are updated as the service runs; jobs by state, the queue, open watch streams and the
// disk are read at each scrape. The endpoint has no authentication and shows only totals (no job,
// scene or user): publish it on loopback or a private network (docs/operations.md).
#pragma once
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <string>

#include <grpcpp/support/status.h>

#include "storage/store.hpp"

struct mg_context;
struct mg_connection;

namespace qdstar::server {

class Metrics {
 public:
  /// A finished call of an RPC (a stream: when it ends), by method and status code.
  void rpc(const std::string& method, grpc::StatusCode code);
  /// A job that ended on a worker: its kind, whether it is a search's trial, its final state, its
  /// wall time (s) and the particle updates it made.
  void job_finished(const std::string& kind, bool trial, const std::string& state, double wall_seconds,
                    std::int64_t particle_updates);
  /// The exposition text: the counters and histograms, then the gauges read now from `store`, the
  /// disk of `data` and `watches_open`.
  std::string text(storage::Store& store, const std::filesystem::path& data, std::int64_t watches_open) const;

  /// Upper bounds of the duration histograms' buckets, s.
  static constexpr std::array<double, 11> kBuckets{0.1, 0.3, 1, 3, 10, 30, 100, 300, 1000, 3000, 10000};

 private:
  struct Histogram {
    std::array<std::uint64_t, kBuckets.size()> counts{};  // per bucket (not cumulative)
    std::uint64_t count = 0;
    double sum = 0;
    void observe(double v);
  };
  mutable std::mutex mu_;
  std::map<std::pair<std::string, std::string>, std::uint64_t> rpcs_;  // (method, code) -> calls
  std::map<std::string, std::uint64_t> finished_;                       // state -> jobs
  std::map<std::string, Histogram> job_seconds_;                        // kind -> histogram
  Histogram trial_seconds_;
  std::uint64_t particle_updates_ = 0;
};

/// The HTTP endpoint (civetweb): GET /metrics answers render(); anything else 404.
class MetricsServer {
 public:
  /// Listen on `listen` (HOST:PORT). Throws std::runtime_error naming the address when it cannot.
  MetricsServer(const std::string& listen, std::function<std::string()> render);
  ~MetricsServer();
  MetricsServer(const MetricsServer&) = delete;
  MetricsServer& operator=(const MetricsServer&) = delete;
  int port() const;  ///< the port listened on

 private:
  static int handle(::mg_connection* conn, void* self);
  std::function<std::string()> render_;
  mg_context* ctx_ = nullptr;
};

}  // namespace qdstar::server
