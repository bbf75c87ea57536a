// qdstar server: Prometheus metrics (see metrics.hpp).
#include "metrics.hpp"

#include <civetweb.h>

#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "files/disk.hpp"

namespace qdstar::server {
namespace {

std::string code_name(grpc::StatusCode c) {
  static const char* kNames[] = {"OK", "CANCELLED", "UNKNOWN", "INVALID_ARGUMENT", "DEADLINE_EXCEEDED", "NOT_FOUND",
                                 "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION",
                                 "ABORTED", "OUT_OF_RANGE", "UNIMPLEMENTED", "INTERNAL", "UNAVAILABLE", "DATA_LOSS",
                                 "UNAUTHENTICATED"};
  const int i = static_cast<int>(c);
  return i >= 0 && i < 17 ? kNames[i] : std::to_string(i);
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void header(std::ostringstream& o, const char* name, const char* type, const char* help) {
  o << "# HELP " << name << ' ' << help << "\n# TYPE " << name << ' ' << type << '\n';
}

}  // namespace

void Metrics::Histogram::observe(double v) {
  for (std::size_t i = 0; i < kBuckets.size(); ++i)
    if (v <= kBuckets[i]) { ++counts[i]; break; }
  ++count;
  sum += v;
}

void Metrics::rpc(const std::string& method, grpc::StatusCode code) {
  std::lock_guard<std::mutex> lk(mu_);
  ++rpcs_[{method, code_name(code)}];
}

void Metrics::job_finished(const std::string& kind, bool trial, const std::string& state, double wall_seconds,
                           std::int64_t particle_updates) {
  std::lock_guard<std::mutex> lk(mu_);
  ++finished_[state];
  if (wall_seconds >= 0) {
    job_seconds_[kind].observe(wall_seconds);
    if (trial) trial_seconds_.observe(wall_seconds);
  }
  if (particle_updates > 0) particle_updates_ += static_cast<std::uint64_t>(particle_updates);
}

std::string Metrics::text(storage::Store& store, const std::filesystem::path& data, std::int64_t watches_open) const {
  std::ostringstream o;
  const auto histogram = [&](const char* name, const Histogram& h, const std::string& labels) {
    std::uint64_t cumulative = 0;
    const std::string sep = labels.empty() ? "" : ",";
    for (std::size_t i = 0; i < kBuckets.size(); ++i) {
      cumulative += h.counts[i];
      char le[32];
      std::snprintf(le, sizeof le, "%g", kBuckets[i]);
      o << name << "_bucket{" << labels << sep << "le=\"" << le << "\"} " << cumulative << '\n';
    }
    o << name << "_bucket{" << labels << sep << "le=\"+Inf\"} " << h.count << '\n';
    o << name << "_sum" << (labels.empty() ? "" : "{" + labels + "}") << ' ' << num(h.sum) << '\n';
    o << name << "_count" << (labels.empty() ? "" : "{" + labels + "}") << ' ' << h.count << '\n';
  };
  {
    std::lock_guard<std::mutex> lk(mu_);
    header(o, "qdstar_rpcs_total", "counter", "Calls of the API that ended, by method and status code.");
    for (const auto& [k, n] : rpcs_) o << "qdstar_rpcs_total{method=\"" << k.first << "\",code=\"" << k.second << "\"} " << n << '\n';
    header(o, "qdstar_jobs_finished_total", "counter", "Jobs that ended on a worker since the start, by final state.");
    for (const auto& [state, n] : finished_) o << "qdstar_jobs_finished_total{state=\"" << state << "\"} " << n << '\n';
    header(o, "qdstar_job_duration_seconds", "histogram", "Wall time of the jobs that ended on a worker, by kind, s.");
    for (const auto& [kind, h] : job_seconds_) histogram("qdstar_job_duration_seconds", h, "kind=\"" + kind + "\"");
    header(o, "qdstar_trial_duration_seconds", "histogram", "Wall time of the trials of Q_D* searches, s.");
    histogram("qdstar_trial_duration_seconds", trial_seconds_, "");
    header(o, "qdstar_particle_updates_total", "counter",
           "Particle updates (particles x steps) of the jobs that ended; rate() of it is the updates per second.");
    o << "qdstar_particle_updates_total " << particle_updates_ << '\n';
  }
  std::map<std::string, std::int64_t> by_state{{"QUEUED", 0}, {"RUNNING", 0}, {"COMPLETED", 0}, {"FAILED", 0}, {"CANCELLED", 0}};
  std::int64_t queue = 0;
  for (const auto& c : store.job_counts()) {
    by_state[c.state] += c.count;
    if (c.state == storage::kQueued && c.on_worker) queue += c.count;
  }
  header(o, "qdstar_jobs", "gauge", "Jobs in the store by state (searches and their trials each count).");
  for (const auto& [state, n] : by_state) o << "qdstar_jobs{state=\"" << state << "\"} " << n << '\n';
  header(o, "qdstar_queue_depth", "gauge", "Queued jobs waiting for a worker.");
  o << "qdstar_queue_depth " << queue << '\n';
  header(o, "qdstar_watch_streams", "gauge", "Open watch streams.");
  o << "qdstar_watch_streams " << watches_open << '\n';
  std::error_code ec;
  std::int64_t store_bytes = 0;
  for (const char* f : {"qdstar.sqlite", "qdstar.sqlite-wal"}) {
    const auto n = std::filesystem::file_size(data / f, ec);
    if (!ec) store_bytes += static_cast<std::int64_t>(n);
  }
  header(o, "qdstar_store_bytes", "gauge", "Size of the job store (qdstar.sqlite and its WAL), bytes.");
  o << "qdstar_store_bytes " << store_bytes << '\n';
  header(o, "qdstar_disk_free_bytes", "gauge", "Free space on the disk of the data directory, bytes.");
  o << "qdstar_disk_free_bytes " << files::free_bytes(data) << '\n';
  const auto space = std::filesystem::space(data, ec);
  header(o, "qdstar_disk_size_bytes", "gauge", "Size of the disk of the data directory, bytes.");
  o << "qdstar_disk_size_bytes " << (ec ? -1 : static_cast<std::int64_t>(space.capacity)) << '\n';
  return o.str();
}

MetricsServer::MetricsServer(const std::string& listen, std::function<std::string()> render) : render_(std::move(render)) {
  mg_init_library(0);
  const char* options[] = {"listening_ports", listen.c_str(), "num_threads", "2", "request_timeout_ms", "10000", nullptr};
  mg_callbacks callbacks{};
  callbacks.log_message = [](const ::mg_connection*, const char*) { return 1; };  // quiet: errors are thrown
  ctx_ = mg_start(&callbacks, nullptr, options);
  if (ctx_ == nullptr) {
    mg_exit_library();
    throw std::runtime_error("--metrics-listen " + listen + ": cannot listen there (HOST:PORT, a free port)");
  }
  mg_set_request_handler(ctx_, "/", &MetricsServer::handle, this);
}

MetricsServer::~MetricsServer() {
  if (ctx_ != nullptr) {
    mg_stop(ctx_);
    mg_exit_library();
  }
}

int MetricsServer::port() const {
  mg_server_port ports[4];
  const int n = mg_get_server_ports(ctx_, 4, ports);
  return n > 0 ? ports[0].port : 0;
}

int MetricsServer::handle(::mg_connection* conn, void* self) {
  const mg_request_info* ri = mg_get_request_info(conn);
  const std::string uri = ri != nullptr && ri->local_uri != nullptr ? ri->local_uri : "";
  if (uri != "/metrics") {
    mg_printf(conn, "HTTP/1.1 404 Not Found\r\nContent-Type: text/plain\r\nContent-Length: 24\r\nConnection: close\r\n\r\nonly /metrics is served\n");
    return 404;
  }
  std::string body;
  try {
    body = static_cast<MetricsServer*>(self)->render_();
  } catch (const std::exception& e) {
    const std::string msg = std::string("metrics unavailable: ") + e.what() + "\n";
    mg_printf(conn, "HTTP/1.1 500 Internal Server Error\r\nContent-Type: text/plain\r\nContent-Length: %zu\r\nConnection: close\r\n\r\n",
              msg.size());
    mg_write(conn, msg.data(), msg.size());
    return 500;
  }
  mg_printf(conn, "HTTP/1.1 200 OK\r\nContent-Type: text/plain; version=0.0.4; charset=utf-8\r\nContent-Length: %zu\r\nConnection: close\r\n\r\n",
            body.size());
  mg_write(conn, body.data(), body.size());
  return 200;
}

}  // namespace qdstar::server
