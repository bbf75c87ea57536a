// qdstar server: who calls. Bearer tokens per user ("authorization: Bearer TOKEN" metadata), of
// which the store keeps only the SHA-256; `qdstard user add|list|revoke` manages them. A store with
// no users asks for no token (every caller is the local operator, Caller kLocalOperator); from the
// first `user add` on, every call needs a valid one, checked against the store at each call, so a
// revoked token stops working at once, without a restart. gRPC's health service stays open.
#pragma once
#include <atomic>
#include <filesystem>
#include <map>
#include <string>

#include <grpcpp/support/string_ref.h>

#include "jobs.hpp"
#include "storage/store.hpp"

namespace qdstar::server {

class Authenticator {
 public:
  explicit Authenticator(storage::Store& store) : store_(store) {}
  /// The caller of a call with this metadata. ApiError UNAUTHENTICATED for a missing token where
  /// the store has users, and for a malformed, unknown or revoked one.
  Caller authenticate(const std::multimap<grpc::string_ref, grpc::string_ref>& metadata);
  /// Whether tokens are asked for (the store has or had users; once on, on for good).
  bool enabled();

 private:
  storage::Store& store_;
  std::atomic<bool> enabled_{false};
};

/// A new token: "qds_" and 64 hex digits (256 bits from the kernel's random source, getrandom).
/// Random to that degree, a token needs no salt or slow hash: its SHA-256 is what is stored.
std::string new_token();
/// The SHA-256 (hex) of a token, as the store keeps it.
std::string token_hash(const std::string& token);
/// A user name: 1 to 64 of [A-Za-z0-9._-], starting with a letter or digit; else std::invalid_argument.
void check_user_name(const std::string& name);

/// `qdstard user add|list|revoke` on DATA/qdstar.sqlite (the store a running server uses too: SQLite
/// keeps the two consistent). Prints to stdout (add: the token, once) and stderr; returns the exit
/// code (0 ok, 1 the store cannot be opened, 2 a bad name or state).
int user_add(const std::filesystem::path& data, const std::string& name, bool admin);
int user_list(const std::filesystem::path& data);
int user_revoke(const std::filesystem::path& data, const std::string& name);

}  // namespace qdstar::server
