// qdstar storage (private to server/storage): a small RAII wrapper of the SQLite C API: the
// connection (WAL, synchronous = FULL, foreign keys), prepared statements (bind, step, columns) and
// transactions. Every failure is a StoreError naming the operation `op` ("submit_job(job-...)").
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "storage/store_error.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace qdstar::storage::sqlite {

/// An open database file (created if missing): extended result codes, a 5 s busy timeout, WAL
/// journal, synchronous = FULL and foreign keys on. Throws StoreError(kInternal) starting with `op`.
class Connection {
 public:
  Connection(const std::filesystem::path& file, const std::string& op);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  sqlite3* get() const { return db_; }

 private:
  sqlite3* db_ = nullptr;
};

/// A prepared statement; bind() takes 1-based positions; step() is true while rows come.
/// A UNIQUE or PRIMARY KEY violation throws kAlreadyExists, any other failure kInternal.
class Stmt {
 public:
  Stmt(sqlite3* db, std::string_view sql, std::string op);
  ~Stmt();
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& bind(int i, const std::string& v);
  Stmt& bind(int i, const char* v) { return bind(i, std::string(v)); }
  Stmt& bind(int i, std::int64_t v);
  Stmt& bind(int i, int v) { return bind(i, static_cast<std::int64_t>(v)); }
  Stmt& bind(int i, bool v) { return bind(i, static_cast<std::int64_t>(v ? 1 : 0)); }
  Stmt& bind(int i, double v);
  /// Text, or NULL when empty (references to other rows).
  Stmt& bind_ref(int i, const std::string& v);

  bool step();
  /// Run a statement that returns no rows.
  void run() {
    while (step()) {
    }
  }

  std::string text(int col) const;
  std::int64_t int64(int col) const;
  int int32(int col) const { return static_cast<int>(int64(col)); }
  /// A REAL column; NULL (how SQLite stores a bound NaN) reads as NaN.
  double real(int col) const;

 private:
  Stmt& check_bind(int rc);
  [[noreturn]] void fail(const char* stage) const;

  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string op_;
};

/// Rows changed by the last INSERT, UPDATE or DELETE on `db`.
int changes(sqlite3* db);
/// The rowid of the last INSERT on `db`.
std::int64_t last_insert_rowid(sqlite3* db);

/// Run SQL without results (several statements allowed). Throws StoreError(kInternal, op + ": ...").
void exec(sqlite3* db, const char* sql, const std::string& op);

/// One transaction: BEGIN IMMEDIATE for writes (takes the write lock up front, so a
/// read-then-write never fails half-way on a lock upgrade), BEGIN for reads (one consistent view).
/// Rolled back unless commit() was reached.
class Txn {
 public:
  Txn(sqlite3* db, bool write, std::string op);
  ~Txn();
  Txn(const Txn&) = delete;
  Txn& operator=(const Txn&) = delete;
  void commit();
  const std::string& op() const { return op_; }

 private:
  sqlite3* db_;
  std::string op_;
  bool open_ = false;
};

}  // namespace qdstar::storage::sqlite
