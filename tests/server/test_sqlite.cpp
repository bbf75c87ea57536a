// The job store's SQLite wrapper (server/storage/sqlite.hpp): binding and reading each type, NULL
// for an empty reference and NaN, error codes, and a transaction rolled back unless committed.
#include "storage/sqlite.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>

namespace {

using qdstar::storage::StoreError;
using namespace qdstar::storage::sqlite;
namespace fs = std::filesystem;

class SqliteTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("qdstar_sqlite_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(SqliteTest, BindsAndReadsEachType) {
  Connection c(dir_ / "a.sqlite", "open");
  exec(c.get(), "CREATE TABLE t (s TEXT, i INTEGER, r REAL, ref TEXT)", "create");
  Stmt ins(c.get(), "INSERT INTO t VALUES (?, ?, ?, ?)", "insert");
  ins.bind(1, std::string("a\0b", 3)).bind(2, std::int64_t{1} << 40).bind(3, 0.1).bind_ref(4, "").run();
  EXPECT_EQ(last_insert_rowid(c.get()), 1);
  EXPECT_EQ(changes(c.get()), 1);
  Stmt nan(c.get(), "INSERT INTO t VALUES ('n', 0, ?, 'x')", "insert nan");
  nan.bind(1, std::numeric_limits<double>::quiet_NaN()).run();

  Stmt q(c.get(), "SELECT s, i, r, ref IS NULL FROM t ORDER BY rowid", "select");
  ASSERT_TRUE(q.step());
  EXPECT_EQ(q.text(0), std::string("a\0b", 3));
  EXPECT_EQ(q.int64(1), std::int64_t{1} << 40);
  EXPECT_EQ(q.real(2), 0.1);
  EXPECT_EQ(q.int32(3), 1);  // an empty reference is NULL
  ASSERT_TRUE(q.step());
  EXPECT_TRUE(std::isnan(q.real(2)));  // a bound NaN is stored as NULL and reads back as NaN
  EXPECT_FALSE(q.step());
}

TEST_F(SqliteTest, ErrorsNameTheOperationAndCode) {
  Connection c(dir_ / "b.sqlite", "open");
  exec(c.get(), "CREATE TABLE t (k TEXT PRIMARY KEY)", "create");
  Stmt(c.get(), "INSERT INTO t VALUES ('k')", "first").run();
  try {
    Stmt(c.get(), "INSERT INTO t VALUES ('k')", "second insert").run();
    FAIL() << "a duplicate key was accepted";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.code, StoreError::Code::kAlreadyExists);
    EXPECT_NE(std::string(e.what()).find("second insert: SQLite step failed"), std::string::npos) << e.what();
  }
  try {
    Stmt(c.get(), "SELECT nonsense FROM nowhere", "bad sql");
    FAIL() << "bad SQL was prepared";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.code, StoreError::Code::kInternal);
    EXPECT_NE(std::string(e.what()).find("bad sql: SQLite prepare failed"), std::string::npos) << e.what();
  }
}

// A full disk (SQLITE_FULL, here from a page limit on the file) is kResourceExhausted saying so, not
// an internal error: a submit then gets RESOURCE_EXHAUSTED, and a job's end is retried (F10).
TEST_F(SqliteTest, AFullDiskIsResourceExhaustedSayingSo) {
  Connection c(dir_ / "full.sqlite", "open");
  exec(c.get(), "CREATE TABLE t (s TEXT)", "create");
  exec(c.get(), "PRAGMA max_page_count = 8", "limit");
  try {
    for (int i = 0; i < 1000; ++i) Stmt(c.get(), "INSERT INTO t VALUES (?)", "insert row").bind(1, std::string(4000, 'x')).run();
    FAIL() << "the page limit was never reached";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.code, StoreError::Code::kResourceExhausted) << e.what();
    EXPECT_NE(std::string(e.what()).find("no space left on the disk of the job store"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("insert row"), std::string::npos) << e.what();
  }
  try {
    exec(c.get(), "INSERT INTO t VALUES (zeroblob(100000))", "exec insert");
    FAIL() << "the page limit was never reached";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.code, StoreError::Code::kResourceExhausted) << e.what();
  }
}

TEST_F(SqliteTest, TransactionRollsBackUnlessCommitted) {
  Connection c(dir_ / "c.sqlite", "open");
  exec(c.get(), "CREATE TABLE t (x INTEGER)", "create");
  try {
    Txn t(c.get(), true, "txn");
    Stmt(c.get(), "INSERT INTO t VALUES (1)", "insert").run();
    throw std::runtime_error("fail before commit");
  } catch (const std::runtime_error&) {
  }
  {
    Txn t(c.get(), true, "txn");
    Stmt(c.get(), "INSERT INTO t VALUES (2)", "insert").run();
    t.commit();
  }
  Stmt q(c.get(), "SELECT group_concat(x) FROM t", "select");
  ASSERT_TRUE(q.step());
  EXPECT_EQ(q.text(0), "2");
}

TEST_F(SqliteTest, OpensInWalModeWithForeignKeys) {
  Connection c(dir_ / "d.sqlite", "open");
  Stmt j(c.get(), "PRAGMA journal_mode", "journal_mode");
  ASSERT_TRUE(j.step());
  EXPECT_EQ(j.text(0), "wal");
  Stmt f(c.get(), "PRAGMA foreign_keys", "foreign_keys");
  ASSERT_TRUE(f.step());
  EXPECT_EQ(f.int64(0), 1);
  EXPECT_THROW(Connection(dir_ / "missing" / "e.sqlite", "open missing"), StoreError);
}

}  // namespace
