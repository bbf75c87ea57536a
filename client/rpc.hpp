// qdstar client: the connection to qdstard (plaintext or TLS channel, per-call deadline) and gRPC
// errors. Address: --server, else $QDSTAR_SERVER, else localhost:50051. TLS: --tls (the system's
// roots), --tls-ca FILE or $QDSTAR_TLS_CA (that CA), --tls-cert/--tls-key (a client certificate, mTLS).
// Token: --token, else $QDSTAR_TOKEN, sent as "authorization: Bearer TOKEN" on every call.
#pragma once
#include <grpcpp/grpcpp.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "qdstar/v1/service.grpc.pb.h"

namespace qdstar::client {

inline constexpr const char* kDefaultServer = "localhost:50051";

/// The address to use: `flag` when non-empty, else $QDSTAR_SERVER when set and non-empty, else the
/// default.
std::string resolve_server_address(const std::string& flag);

/// The token to send: `flag` when non-empty, else $QDSTAR_TOKEN, else "" (none).
std::string resolve_token(const std::string& flag);

/// How to reach the server: plaintext, or TLS with a CA and an optional client certificate.
struct TlsArgs {
  bool tls = false;        ///< --tls: TLS with the system's roots (implied by ca and cert)
  std::string ca;          ///< --tls-ca FILE (PEM), else $QDSTAR_TLS_CA
  std::string cert, key;   ///< --tls-cert / --tls-key FILE (PEM), else $QDSTAR_TLS_CERT / $QDSTAR_TLS_KEY
};

/// The channel credentials of `a` (environment variables filled in where the flags are empty):
/// plaintext when no TLS was asked for. Throws UsageError naming a file that cannot be read, or a
/// certificate given without its key.
std::shared_ptr<grpc::ChannelCredentials> channel_credentials(TlsArgs a);

/// "INVALID_ARGUMENT", "NOT_FOUND", ... ("CODE_17" for a code gRPC does not name).
std::string status_code_name(grpc::StatusCode code);

/// A call that did not return OK: exit code 3. what() = "CODE: message", plus "(server ADDR)" when
/// the server could not be reached (UNAVAILABLE, DEADLINE_EXCEEDED).
class RpcError : public std::runtime_error {
 public:
  RpcError(const grpc::Status& status, const std::string& address);
  grpc::StatusCode code() const { return code_; }

 private:
  grpc::StatusCode code_;
};

class Connection {
 public:
  /// timeout_seconds: deadline of each unary call (s); <= 0 means none. Streams have none.
  /// token: sent with every call ("" = none).
  Connection(std::string address, double timeout_seconds,
             std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials(),
             std::string token = "");

  v1::QdstarService::Stub& stub() { return *stub_; }
  const std::string& address() const { return address_; }
  /// Ready `ctx` for a call: the token, and the deadline of a unary call (`unary` false: a stream,
  /// which has none).
  void prepare(grpc::ClientContext& ctx, bool unary = true) const;
  /// Throw RpcError unless `status` is OK.
  void check(const grpc::Status& status) const;

 private:
  std::string address_;
  double timeout_seconds_;
  std::string token_;
  std::unique_ptr<v1::QdstarService::Stub> stub_;
};

}  // namespace qdstar::client
