// qdstar server: the gRPC service of `qdstard serve`. Handlers check the request and call the job
// manager; nothing here runs a simulation. Watch streams send the current state first, then the
// latest state at each change (a slow reader skips intermediate states, it never holds a job back),
// and end with UNAVAILABLE when the server drains. Every call is made on behalf of the caller its token
// names (auth.hpp); gRPC's health service needs none; reflection follows --reflection.
#include "service.hpp"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <google/protobuf/stubs/logging.h>

#include <fcntl.h>
#include <pthread.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string_view>

#include "qdstar/v1/service.grpc.pb.h"
#include "auth.hpp"
#include "limits.hpp"
#include "metrics.hpp"
#include "storage/sha256.hpp"
#include "validation.hpp"
#include "watch.hpp"

namespace qdstar::server {
namespace {

using grpc::ServerContext;
using grpc::Status;
using grpc::StatusCode;

/// Runs `f`, mapping ApiError (and anything unexpected) to a status.
template <class F>
Status call(F&& f) {
  try {
    f();
    return Status::OK;
  } catch (const ApiError& e) {
    return Status(e.code, capped(e.message));
  } catch (const std::exception& e) {
    return Status(StatusCode::INTERNAL, capped(e.what()));
  }
}

/// `call`, counted in the metrics under `method`.
template <class F>
Status counted(Metrics& metrics, const char* method, F&& f) {
  Status s = call(std::forward<F>(f));
  metrics.rpc(method, s.error_code());
  return s;
}

/// libprotobuf's log lines (one for every request with invalid UTF-8 in a string, for instance) at
/// most one per 10 s, with the count of those dropped since: a client cannot flood the server's log.
/// The handler is the process's (libprotobuf has one); it serves only `qdstard serve`.
void throttled_protobuf_log(google::protobuf::LogLevel level, const char* file, int line, const std::string& message) {
  static std::mutex mu;
  static std::chrono::steady_clock::time_point last{};
  static long dropped = 0;
  std::lock_guard<std::mutex> lk(mu);
  const auto now = std::chrono::steady_clock::now();
  if (level < google::protobuf::LOGLEVEL_FATAL && last != std::chrono::steady_clock::time_point{} &&
      now - last < std::chrono::seconds(10)) {
    ++dropped;
    return;
  }
  std::fprintf(stderr, "qdstard: libprotobuf %s:%d: %s", file, line, capped(message).c_str());
  if (dropped > 0) std::fprintf(stderr, " (%ld similar lines in the last 10 s not shown)", dropped);
  std::fputc('\n', stderr);
  last = now;
  dropped = 0;
}

using ServiceBase = v1::QdstarService::WithCallbackMethod_WatchJob<
    v1::QdstarService::WithCallbackMethod_WatchSweep<v1::QdstarService::Service>>;

class Service final : public ServiceBase {
 public:
  Service(JobManager& m, Authenticator& auth, const ServeConfig& cfg)
      : m_(m),
        auth_(auth),
        rate_(cfg.max_calls_per_second),
        failures_(cfg.max_failed_auth_per_second),
        slots_(cfg.max_watches_per_user, cfg.max_watches),
        pump_(m, [this](const grpc::CallbackServerContext* ctx, bool opening) { return caller(ctx, opening); }, slots_) {}

  /// After the server has shut down (no stream is left): the pump's thread stops.
  void stop() { pump_.stop(); }

  Status SubmitJob(ServerContext* ctx, const v1::SubmitJobRequest* req, v1::SubmitJobResponse* out) override {
    return counted(m_.metrics(), "SubmitJob", [&] { *out = m_.submit_job(who(ctx), *req); });
  }
  Status GetJob(ServerContext* ctx, const v1::GetJobRequest* req, v1::Job* out) override {
    return counted(m_.metrics(), "GetJob", [&] { *out = m_.get_job(who(ctx), req->id()); });
  }
  Status ListJobs(ServerContext* ctx, const v1::ListJobsRequest* req, v1::ListJobsResponse* out) override {
    return counted(m_.metrics(), "ListJobs", [&] { *out = m_.list_jobs(who(ctx), *req); });
  }
  Status CancelJob(ServerContext* ctx, const v1::CancelJobRequest* req, v1::Job* out) override {
    return counted(m_.metrics(), "CancelJob", [&] { *out = m_.cancel_job(who(ctx), req->id()); });
  }
  Status SubmitSweep(ServerContext* ctx, const v1::SubmitSweepRequest* req, v1::SubmitSweepResponse* out) override {
    return counted(m_.metrics(), "SubmitSweep", [&] { *out = m_.submit_sweep(who(ctx), *req); });
  }
  Status GetSweep(ServerContext* ctx, const v1::GetSweepRequest* req, v1::Sweep* out) override {
    return counted(m_.metrics(), "GetSweep", [&] { *out = m_.get_sweep(who(ctx), req->id()); });
  }
  Status ListSweeps(ServerContext* ctx, const v1::ListSweepsRequest* req, v1::ListSweepsResponse* out) override {
    return counted(m_.metrics(), "ListSweeps", [&] { *out = m_.list_sweeps(who(ctx), *req); });
  }
  Status CancelSweep(ServerContext* ctx, const v1::CancelSweepRequest* req, v1::Sweep* out) override {
    return counted(m_.metrics(), "CancelSweep", [&] { *out = m_.cancel_sweep(who(ctx), req->id()); });
  }
  Status QueryCurve(ServerContext* ctx, const v1::QueryCurveRequest* req, v1::QdstarCurve* out) override {
    return counted(m_.metrics(), "QueryCurve", [&] { *out = m_.curve(who(ctx), *req); });
  }

  // Watch streams run on the callback API (watch.hpp): an open stream holds no thread.
  grpc::ServerWriteReactor<v1::JobUpdate>* WatchJob(grpc::CallbackServerContext* ctx, const v1::WatchJobRequest* req) override {
    return pump_.watch_job(ctx, req->id());
  }
  grpc::ServerWriteReactor<v1::SweepUpdate>* WatchSweep(grpc::CallbackServerContext* ctx, const v1::WatchSweepRequest* req) override {
    return pump_.watch_sweep(ctx, req->id());
  }

  Status FetchSnapshot(ServerContext* ctx, const v1::FetchSnapshotRequest* req, grpc::ServerWriter<v1::SnapshotChunk>* w) override {
    Status s = fetch_snapshot(ctx, req, w);
    m_.metrics().rpc("FetchSnapshot", s.error_code());
    return s;
  }

  int watch_streams() const { return slots_.open(); }

 private:
  Status fetch_snapshot(ServerContext* ctx, const v1::FetchSnapshotRequest* req, grpc::ServerWriter<v1::SnapshotChunk>* w) {
    if (req->chunk_size() < 0 || req->chunk_size() > (4 << 20))
      return Status(StatusCode::INVALID_ARGUMENT, "chunk_size: must be in [0, 4194304] bytes");
    JobManager::SnapshotFile file;
    if (Status s = call([&] { file = m_.snapshot_file(who(ctx), req->job_id(), req->name()); }); !s.ok()) return s;
    const std::string name = file.path.filename().string();
    // The file checked by snapshot_file, opened without following a link swapped in since.
    const int fd = ::open(file.path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
    struct stat st {};
    if (fd < 0 || ::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
      if (fd >= 0) ::close(fd);
      return Status(StatusCode::DATA_LOSS, "snapshot " + name + " cannot be opened as a regular file: not served");
    }
    const auto total = static_cast<std::int64_t>(st.st_size);
    const std::size_t chunk = req->chunk_size() > 0 ? static_cast<std::size_t>(req->chunk_size()) : (1u << 20);
    std::string buf(chunk, '\0');
    storage::Sha256 sha;
    std::int64_t offset = 0;
    Status out = Status::OK;
    do {
      std::size_t got = 0;
      while (got < chunk) {
        const auto n = ::read(fd, buf.data() + got, chunk - got);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;
        got += static_cast<std::size_t>(n);
      }
      sha.update(std::string_view(buf.data(), got));
      v1::SnapshotChunk c;
      c.set_name(name);
      c.set_total_size(total);
      c.set_offset(offset);
      c.set_data(buf.data(), got);
      if (ctx->IsCancelled() || !w->Write(c)) { out = Status(StatusCode::CANCELLED, "the reader went away"); break; }
      offset += static_cast<std::int64_t>(got);
      if (got < chunk) break;
    } while (offset < total);
    ::close(fd);
    if (!out.ok()) return out;
    if (offset != total) return Status(StatusCode::DATA_LOSS, "snapshot " + name + " changed while it was read");
    // The client keeps the file only on OK: a file altered since it was written is refused at the end.
    if (!file.sha256.empty() && storage::hex(sha.digest()) != file.sha256)
      return Status(StatusCode::DATA_LOSS, "snapshot " + name + " is damaged (its SHA-256 differs from the one recorded when it was written): discard the download");
    return Status::OK;
  }

  /// The caller of a call, which counts against their call rate (`counted`). A client address that
  /// sent too many missing or bad tokens is refused before its token is looked up, whatever it sends,
  /// and each refused call counts as one more: it gets in again only after a pause.
  Caller caller(const grpc::ServerContextBase* ctx, bool counted) {
    const std::string from = peer_host(ctx->peer());
    if (!failures_.has_room(from)) {
      failures_.charge(from);
      throw ApiError{StatusCode::RESOURCE_EXHAUSTED,
                     "too many calls with a missing or bad token from " + from +
                         " (the limit of qdstard serve --max-failed-auth-per-second): retry after a pause"};
    }
    Caller c;
    try {
      c = auth_.authenticate(ctx->client_metadata());
    } catch (const ApiError& e) {
      if (e.code == StatusCode::UNAUTHENTICATED) failures_.charge(from);
      throw;
    }
    if (counted) rate_.admit(c.user);
    return c;
  }
  Caller who(const ServerContext* ctx) { return caller(ctx, true); }

  JobManager& m_;
  Authenticator& auth_;
  RateLimiter rate_;
  RateLimiter failures_;  ///< UNAUTHENTICATED calls per client address
  StreamSlots slots_;
  WatchPump pump_;
};

}  // namespace

namespace {

/// A PEM file's text; throws std::runtime_error naming the option and the file.
std::string read_pem(const std::string& path, const char* option) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  if (in) s << in.rdbuf();
  if (!in || s.str().find("-----BEGIN") == std::string::npos)
    throw std::runtime_error(std::string(option) + " " + path + ": cannot read a PEM file there");
  return s.str();
}

/// The port's credentials: TLS from the configured files (client certificates required when a client
/// CA is given), or plaintext, which only a loopback address (or --insecure) gets.
std::shared_ptr<grpc::ServerCredentials> server_credentials(const ServeConfig& c) {
  if (c.tls_cert.empty() != c.tls_key.empty())
    throw std::runtime_error("--tls-cert and --tls-key go together (the server's certificate chain and its private key)");
  if (c.tls_cert.empty()) {
    if (!c.tls_client_ca.empty()) throw std::runtime_error("--tls-client-ca needs --tls-cert and --tls-key");
    if (!is_loopback_listen(c.listen) && !c.insecure)
      throw std::runtime_error("refusing to listen on " + c.listen +
                               " without TLS: anyone who reaches the port could read and cancel every job. Give "
                               "--tls-cert and --tls-key (deploy/make_certs.sh makes a test CA), listen on "
                               "127.0.0.1, or pass --insecure to do it anyway");
    return grpc::InsecureServerCredentials();
  }
  grpc::SslServerCredentialsOptions o(c.tls_client_ca.empty() ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                                                              : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  o.pem_key_cert_pairs.push_back({read_pem(c.tls_key, "--tls-key"), read_pem(c.tls_cert, "--tls-cert")});
  if (!c.tls_client_ca.empty()) o.pem_root_certs = read_pem(c.tls_client_ca, "--tls-client-ca");
  return grpc::SslServerCredentials(o);
}

}  // namespace

int serve(const ServeConfig& config) {
  // SIGTERM/SIGINT go to one thread that waits for them (sigwait): blocked everywhere else.
  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGTERM);
  sigaddset(&sigs, SIGINT);
  pthread_sigmask(SIG_BLOCK, &sigs, nullptr);

  std::shared_ptr<grpc::ServerCredentials> credentials;
  try {
    credentials = server_credentials(config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qdstard: %s\n", e.what());
    return 2;
  }
  std::unique_ptr<JobManager> manager;
  try {
    manager = std::make_unique<JobManager>(config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qdstard: cannot open %s: %s\n", config.data.c_str(), e.what());
    return 1;
  }
  Authenticator auth(manager->store());
  const bool tokens = auth.enabled();
  if (!tokens && !is_loopback_listen(config.listen) && !config.insecure) {
    std::fprintf(stderr,
                 "qdstard: refusing to listen on %s without users: anyone who reaches the port could read and cancel "
                 "every job. Add one with `qdstard user add NAME --admin --data %s` (every call then needs its token), "
                 "listen on 127.0.0.1, or pass --insecure to do it anyway\n",
                 config.listen.c_str(), config.data.c_str());
    return 2;
  }
  const bool reflection = config.reflection == "on" || (config.reflection == "auto" && !tokens);
  google::protobuf::SetLogHandler(&throttled_protobuf_log);
  Service service(*manager, auth, config);
  grpc::EnableDefaultHealthCheckService(true);
  if (reflection) grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(config.listen, credentials, &port);
  builder.RegisterService(&service);
  builder.SetMaxSendMessageSize(16 << 20);
  builder.SetMaxReceiveMessageSize(4 << 20);  // gRPC's default, set here on purpose: a request is at most 4 MiB
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    std::fprintf(stderr, "qdstard: cannot listen on %s\n", config.listen.c_str());
    return 1;
  }
  manager->start();
  auto* health = server->GetHealthCheckService();
  if (health) health->SetServingStatus(true);
  std::unique_ptr<MetricsServer> metrics;
  if (!config.metrics_listen.empty()) {
    try {
      metrics = std::make_unique<MetricsServer>(config.metrics_listen, [&] {
        return manager->metrics().text(manager->store(), config.data, service.watch_streams());
      });
    } catch (const std::exception& e) {
      std::fprintf(stderr, "qdstard: %s\n", e.what());
      server->Shutdown();
      manager->drain();
      return 2;
    }
    std::fprintf(stderr, "qdstard: metrics on http://%s/metrics (Prometheus text; no authentication)\n",
                 config.metrics_listen.c_str());
  }
  std::fprintf(stderr, "qdstard: serving on %s (%s; %s; reflection %s; data %s, %d worker(s))\n", config.listen.c_str(),
               config.tls_cert.empty() ? "plaintext"
               : config.tls_client_ca.empty() ? "TLS"
                                              : "TLS, client certificates required",
               tokens ? "tokens required" : "no users: no token asked for", reflection ? "on" : "off",
               config.data.c_str(), config.workers);
  std::fflush(stderr);

  int sig = 0;
  sigwait(&sigs, &sig);
  std::fprintf(stderr, "qdstard: %s: draining (running jobs checkpoint and return to the queue)\n",
               sig == SIGTERM ? "SIGTERM" : "SIGINT");
  if (health) health->SetServingStatus(false);
  manager->drain();
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  server->Wait();
  service.stop();
  metrics.reset();
  manager.reset();
  std::fprintf(stderr, "qdstard: stopped\n");
  return 0;
}

}  // namespace qdstar::server
