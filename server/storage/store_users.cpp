// qdstar storage: the job store's users (see store.hpp): names, roles and the SHA-256 of each bearer
// token. Every Store method is one transaction with prepared statements (storage/sqlite.hpp).
#include <utility>

#include "storage/sqlite.hpp"
#include "storage/store.hpp"
#include "storage/store_rows.hpp"

namespace qdstar::storage {
namespace {

using Code = StoreError::Code;
using sqlite::Stmt;
using sqlite::Txn;
using namespace rows;

constexpr const char* kUserColumns = "name, admin, created_ms, revoked_ms";

UserRecord user_from_row(const Stmt& s) {
  return {s.text(0), s.int64(1) != 0, s.int64(2), s.int64(3)};
}

}  // namespace

void Store::add_user(const std::string& name, const std::string& token_hash, bool admin) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), true, "add_user(" + name + ")");
  {
    Stmt s(db_->get(), "SELECT revoked_ms FROM users WHERE name = ?", t.op());
    if (s.bind(1, name).step() && s.int64(0) == 0)
      throw StoreError(Code::kAlreadyExists, "user " + name + " exists and holds a valid token: revoke it first to issue a new one");
  }
  Stmt s(db_->get(),
         "INSERT INTO users (name, token_hash, admin, created_ms, revoked_ms) VALUES (?, ?, ?, ?, 0) "
         "ON CONFLICT(name) DO UPDATE SET token_hash = excluded.token_hash, admin = excluded.admin, "
         "created_ms = excluded.created_ms, revoked_ms = 0",
         t.op());
  s.bind(1, name).bind(2, token_hash).bind(3, admin).bind(4, now_ms()).run();
  t.commit();
}

void Store::revoke_user(const std::string& name) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), true, "revoke_user(" + name + ")");
  {
    Stmt s(db_->get(), "SELECT revoked_ms FROM users WHERE name = ?", t.op());
    if (!s.bind(1, name).step()) throw StoreError(Code::kNotFound, "no user " + name);
    if (s.int64(0) != 0) throw StoreError(Code::kFailedPrecondition, "user " + name + " is already revoked");
  }
  Stmt s(db_->get(), "UPDATE users SET revoked_ms = ? WHERE name = ?", t.op());
  s.bind(1, now_ms()).bind(2, name).run();
  t.commit();
}

std::vector<UserRecord> Store::list_users() {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), false, "list_users");
  Stmt s(db_->get(), std::string("SELECT ") + kUserColumns + " FROM users ORDER BY name", t.op());
  std::vector<UserRecord> out;
  while (s.step()) out.push_back(user_from_row(s));
  t.commit();
  return out;
}

std::optional<UserRecord> Store::user_by_token_hash(const std::string& token_hash) {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), false, "user_by_token_hash");
  Stmt s(db_->get(), std::string("SELECT ") + kUserColumns + " FROM users WHERE token_hash = ? AND revoked_ms = 0",
         t.op());
  std::optional<UserRecord> out;
  if (s.bind(1, token_hash).step()) out = user_from_row(s);
  t.commit();
  return out;
}

bool Store::has_users() {
  std::lock_guard lk(mu_);
  Txn t(db_->get(), false, "has_users");
  Stmt s(db_->get(), "SELECT EXISTS (SELECT 1 FROM users)", t.op());
  const bool any = s.step() && s.int64(0) != 0;
  t.commit();
  return any;
}

}  // namespace qdstar::storage
