// qdstar server: tokens, the caller of a call, and `qdstard user` (see auth.hpp).
#include "auth.hpp"

#include <sys/random.h>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <ctime>
#include <stdexcept>

#include "storage/sha256.hpp"
#include "validation.hpp"

namespace qdstar::server {
namespace {

constexpr const char* kTokenPrefix = "qds_";

ApiError unauthenticated(const std::string& why) { return ApiError{grpc::StatusCode::UNAUTHENTICATED, why}; }

std::string utc(std::int64_t ms) {
  if (ms <= 0) return "-";
  const std::time_t t = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", &tm);
  return buf;
}

}  // namespace

bool Authenticator::enabled() {
  if (!enabled_ && store_.has_users()) enabled_ = true;
  return enabled_;
}

Caller Authenticator::authenticate(const std::multimap<grpc::string_ref, grpc::string_ref>& metadata) {
  const auto it = metadata.find("authorization");
  if (it == metadata.end()) {
    if (!enabled()) return kLocalOperator;
    throw unauthenticated("this server asks for a token: pass --token TOKEN or set QDSTAR_TOKEN (an operator makes one "
                          "with `qdstard user add NAME --data DIR`)");
  }
  const std::string value(it->second.data(), it->second.size());
  const auto space = value.find(' ');
  std::string scheme = value.substr(0, space);
  for (auto& c : scheme) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (space == std::string::npos || scheme != "bearer")
    throw unauthenticated("the authorization metadata must read \"Bearer TOKEN\"");
  const std::string token = value.substr(space + 1);
  if (token.size() > 256) throw unauthenticated("the token is not valid (unknown or revoked)");
  const auto user = guarded([&] { return store_.user_by_token_hash(token_hash(token)); });
  if (!user) throw unauthenticated("the token is not valid (unknown or revoked)");
  enabled_ = true;
  return Caller{user->name, user->admin};
}

std::string new_token() {
  unsigned char bytes[32];
  std::size_t got = 0;
  while (got < sizeof bytes) {
    const auto n = ::getrandom(bytes + got, sizeof bytes - got, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw std::runtime_error("getrandom failed: cannot make a token");
    got += static_cast<std::size_t>(n);
  }
  std::string out = kTokenPrefix;
  static constexpr char kHex[] = "0123456789abcdef";
  for (const unsigned char b : bytes) {
    out += kHex[b >> 4];
    out += kHex[b & 15];
  }
  return out;
}

std::string token_hash(const std::string& token) { return storage::sha256_hex(token); }

void check_user_name(const std::string& name) {
  const auto ok_char = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-'; };
  bool ok = !name.empty() && name.size() <= 64 && std::isalnum(static_cast<unsigned char>(name[0]));
  for (const char c : name) ok = ok && ok_char(c);
  if (!ok)
    throw std::invalid_argument("user name \"" + name.substr(0, 64) +
                                "\": 1 to 64 of A-Z a-z 0-9 . _ -, starting with a letter or digit");
}

namespace {

/// The store of DATA (created for `add` where missing, as `serve` would; its checks, too).
std::unique_ptr<storage::Store> open_store(const std::filesystem::path& data, bool create) {
  const auto db = data / "qdstar.sqlite";
  std::error_code ec;
  if (!create && !std::filesystem::exists(db, ec))
    throw std::runtime_error("no job store at " + db.string() + " (qdstard serve --data " + data.string() + " makes one)");
  std::filesystem::create_directories(data, ec);
  check_store_beside_jobs(data);
  return std::make_unique<storage::Store>(db);
}

template <class F>
int user_command(const char* what, F&& f) {
  try {
    f();
    return 0;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "qdstard user %s: %s\n", what, e.what());
    return 2;
  } catch (const storage::StoreError& e) {
    std::fprintf(stderr, "qdstard user %s: %s\n", what, e.what());
    return e.code == storage::StoreError::Code::kInternal ? 1 : 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qdstard user %s: %s\n", what, e.what());
    return 1;
  }
}

}  // namespace

int user_add(const std::filesystem::path& data, const std::string& name, bool admin) {
  return user_command("add", [&] {
    check_user_name(name);
    auto store = open_store(data, true);
    const std::string token = new_token();
    store->add_user(name, token_hash(token), admin);
    std::printf("%s\n", token.c_str());
    std::fflush(stdout);
    std::fprintf(stderr,
                 "qdstard: user %s added%s. The token above is shown this once (the store keeps only its SHA-256): "
                 "give it to %s, who passes it as --token or QDSTAR_TOKEN. From now on every call needs a token.\n",
                 name.c_str(), admin ? " as an admin (sees every user's jobs)" : "", name.c_str());
  });
}

int user_list(const std::filesystem::path& data) {
  return user_command("list", [&] {
    auto store = open_store(data, false);
    std::printf("%-24s %-6s %-20s %s\n", "NAME", "ROLE", "TOKEN ISSUED", "STATE");
    for (const auto& u : store->list_users())
      std::printf("%-24s %-6s %-20s %s\n", u.name.c_str(), u.admin ? "admin" : "user", utc(u.created_ms).c_str(),
                  u.revoked_ms == 0 ? "active" : ("revoked " + utc(u.revoked_ms)).c_str());
  });
}

int user_revoke(const std::filesystem::path& data, const std::string& name) {
  return user_command("revoke", [&] {
    check_user_name(name);
    auto store = open_store(data, false);
    store->revoke_user(name);
    std::fprintf(stderr, "qdstard: the token of %s is revoked (a running server refuses it from the next call); "
                         "their jobs stay; `qdstard user add %s` issues a new token\n", name.c_str(), name.c_str());
  });
}

}  // namespace qdstar::server
