// qdstar storage: the SQLite wrapper (see sqlite.hpp).
#include "storage/sqlite.hpp"

#include <sqlite3.h>

#include <limits>
#include <utility>

namespace qdstar::storage::sqlite {

using Code = StoreError::Code;

Connection::Connection(const std::filesystem::path& file, const std::string& op) {
  const std::string name = file.string();
  const int rc = sqlite3_open_v2(name.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
                                 nullptr);
  if (rc != SQLITE_OK) {
    const std::string msg = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw StoreError(Code::kInternal, op + ": " + msg);
  }
  try {
    sqlite3_extended_result_codes(db_, 1);
    if (sqlite3_busy_timeout(db_, 5000) != SQLITE_OK) {
      throw StoreError(Code::kInternal, op + ": busy_timeout: " + sqlite3_errmsg(db_));
    }
    {
      Stmt s(db_, "PRAGMA journal_mode = WAL", op + ": journal_mode");
      const std::string mode = s.step() ? s.text(0) : "";
      if (mode != "wal")
        throw StoreError(Code::kInternal, op + ": cannot use WAL journal mode (got \"" + mode + "\")");
    }
    // synchronous = FULL: in WAL mode NORMAL survives a process crash but may lose the last
    // commits on power loss; a job the client was told about (or a result reported done) must not
    // vanish, and an fsync per commit is nothing next to a simulation job.
    exec(db_, "PRAGMA synchronous = FULL", op + ": synchronous");
    exec(db_, "PRAGMA foreign_keys = ON", op + ": foreign_keys");
    {
      Stmt s(db_, "PRAGMA foreign_keys", op + ": foreign_keys");
      if (!s.step() || s.int64(0) != 1) throw StoreError(Code::kInternal, op + ": foreign keys not supported");
    }
  } catch (...) {
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw;
  }
}

Connection::~Connection() { sqlite3_close_v2(db_); }

int changes(sqlite3* db) { return sqlite3_changes(db); }

std::int64_t last_insert_rowid(sqlite3* db) { return sqlite3_last_insert_rowid(db); }

// ---- statements ----------------------------------------------------------------------------------

Stmt::Stmt(sqlite3* db, std::string_view sql, std::string op) : db_(db), op_(std::move(op)) {
  const int rc = sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &stmt_, nullptr);
  if (rc != SQLITE_OK) fail("prepare");
}

Stmt::~Stmt() { sqlite3_finalize(stmt_); }

Stmt& Stmt::bind(int i, const std::string& v) {
  return check_bind(sqlite3_bind_text64(stmt_, i, v.data(), v.size(), SQLITE_TRANSIENT, SQLITE_UTF8));
}
Stmt& Stmt::bind(int i, std::int64_t v) { return check_bind(sqlite3_bind_int64(stmt_, i, v)); }
Stmt& Stmt::bind(int i, double v) { return check_bind(sqlite3_bind_double(stmt_, i, v)); }
Stmt& Stmt::bind_ref(int i, const std::string& v) {
  return v.empty() ? check_bind(sqlite3_bind_null(stmt_, i)) : bind(i, v);
}

bool Stmt::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  fail("step");
}

std::string Stmt::text(int col) const {
  const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, col));
  if (p == nullptr) return {};
  return std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)));
}

std::int64_t Stmt::int64(int col) const { return sqlite3_column_int64(stmt_, col); }

double Stmt::real(int col) const {
  return sqlite3_column_type(stmt_, col) == SQLITE_NULL ? std::numeric_limits<double>::quiet_NaN()
                                                        : sqlite3_column_double(stmt_, col);
}

Stmt& Stmt::check_bind(int rc) {
  if (rc != SQLITE_OK) fail("bind");
  return *this;
}

namespace {

/// A full disk (SQLITE_FULL): kResourceExhausted with a message that says so.
[[noreturn]] void throw_full(sqlite3* db, const std::string& op) {
  throw StoreError(Code::kResourceExhausted, op + ": no space left on the disk of the job store (SQLite: " +
                                                 sqlite3_errmsg(db) + "); free space there");
}

}  // namespace

void Stmt::fail(const char* stage) const {
  const int code = sqlite3_extended_errcode(db_);
  if ((code & 0xff) == SQLITE_FULL) throw_full(db_, op_);
  const Code c = (code == SQLITE_CONSTRAINT_UNIQUE || code == SQLITE_CONSTRAINT_PRIMARYKEY) ? Code::kAlreadyExists
                                                                                           : Code::kInternal;
  throw StoreError(c, op_ + ": SQLite " + stage + " failed: " + sqlite3_errmsg(db_));
}

// ---- exec and transactions -----------------------------------------------------------------------

void exec(sqlite3* db, const char* sql, const std::string& op) {
  char* msg = nullptr;
  const int rc = sqlite3_exec(db, sql, nullptr, nullptr, &msg);
  if (rc != SQLITE_OK) {
    std::string text = msg != nullptr ? msg : sqlite3_errmsg(db);
    sqlite3_free(msg);
    if ((rc & 0xff) == SQLITE_FULL || (sqlite3_extended_errcode(db) & 0xff) == SQLITE_FULL) throw_full(db, op);
    throw StoreError(Code::kInternal, op + ": " + text);
  }
}

Txn::Txn(sqlite3* db, bool write, std::string op) : db_(db), op_(std::move(op)) {
  exec(db_, write ? "BEGIN IMMEDIATE" : "BEGIN", op_ + ": begin");
  open_ = true;
}

Txn::~Txn() {
  // After some errors (SQLITE_FULL, SQLITE_IOERR) SQLite has rolled back already.
  if (open_ && sqlite3_get_autocommit(db_) == 0) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
}

void Txn::commit() {
  exec(db_, "COMMIT", op_ + ": commit");
  open_ = false;
}

}  // namespace qdstar::storage::sqlite
