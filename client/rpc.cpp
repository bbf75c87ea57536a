// qdstar client: connection and gRPC status handling.
#include "rpc.hpp"

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "common.hpp"

namespace qdstar::client {

std::string resolve_server_address(const std::string& flag) {
  if (!flag.empty()) return flag;
  const char* env = std::getenv("QDSTAR_SERVER");
  if (env != nullptr && env[0] != '\0') return env;
  return kDefaultServer;
}

std::string resolve_token(const std::string& flag) {
  if (!flag.empty()) return flag;
  const char* env = std::getenv("QDSTAR_TOKEN");
  return env != nullptr ? env : "";
}

std::string status_code_name(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::UNKNOWN:
      return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED:
      return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS:
      return "DATA_LOSS";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    default:
      return "CODE_" + std::to_string(static_cast<int>(code));
  }
}

namespace {

std::string describe(const grpc::Status& status, const std::string& address) {
  std::string text = status_code_name(status.error_code());
  if (!status.error_message().empty()) text += ": " + status.error_message();
  if (status.error_code() == grpc::StatusCode::UNAVAILABLE ||
      status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) {
    text += " (server " + address + ")";
  }
  return text;
}

}  // namespace

RpcError::RpcError(const grpc::Status& status, const std::string& address)
    : std::runtime_error(describe(status, address)), code_(status.error_code()) {}

Connection::Connection(std::string address, double timeout_seconds, std::shared_ptr<grpc::ChannelCredentials> credentials,
                       std::string token)
    : address_(std::move(address)),
      timeout_seconds_(timeout_seconds),
      token_(std::move(token)),
      stub_(v1::QdstarService::NewStub(grpc::CreateChannel(address_, std::move(credentials)))) {}

namespace {

std::string env_or(const std::string& flag, const char* name) {
  if (!flag.empty()) return flag;
  const char* v = std::getenv(name);
  return v != nullptr ? v : "";
}

std::string read_pem(const std::string& path, const char* option) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  if (in) s << in.rdbuf();
  if (!in || s.str().empty()) throw UsageError(std::string(option) + " " + path + ": cannot read the file (PEM expected)");
  return s.str();
}

}  // namespace

std::shared_ptr<grpc::ChannelCredentials> channel_credentials(TlsArgs a) {
  a.ca = env_or(a.ca, "QDSTAR_TLS_CA");
  a.cert = env_or(a.cert, "QDSTAR_TLS_CERT");
  a.key = env_or(a.key, "QDSTAR_TLS_KEY");
  if (a.cert.empty() != a.key.empty())
    throw UsageError("--tls-cert and --tls-key go together (a client certificate and its private key)");
  if (!a.tls && a.ca.empty() && a.cert.empty()) return grpc::InsecureChannelCredentials();
  grpc::SslCredentialsOptions o;  // empty pem_root_certs: the system's roots
  if (!a.ca.empty()) o.pem_root_certs = read_pem(a.ca, "--tls-ca");
  if (!a.cert.empty()) {
    o.pem_cert_chain = read_pem(a.cert, "--tls-cert");
    o.pem_private_key = read_pem(a.key, "--tls-key");
  }
  return grpc::SslCredentials(o);
}

void Connection::prepare(grpc::ClientContext& ctx, bool unary) const {
  if (!token_.empty()) ctx.AddMetadata("authorization", "Bearer " + token_);
  if (!unary || !(timeout_seconds_ > 0)) return;
  const auto ms = static_cast<long long>(timeout_seconds_ * 1000.0);
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(ms));
}

void Connection::check(const grpc::Status& status) const {
  if (!status.ok()) throw RpcError(status, address_);
}

}  // namespace qdstar::client
