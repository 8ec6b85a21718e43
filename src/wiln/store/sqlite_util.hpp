#pragma once
// Thin RAII layer over the SQLite C API used by the map database (internal to the store module): prepared
// statements, one use of a statement (bind → step → reset, so no statement keeps a read lock open), and
// transactions. Every SQLite error becomes a wiln::FileError naming the file and what was being done.
#include <sqlite3.h>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace wiln::store::detail {

// Throws the wiln::FileError for SQLite result code `rc` on connection `db` (may be null).
[[noreturn]] void throw_sqlite(sqlite3* db, int rc, const std::string& file, const std::string& doing);

// Runs SQL that returns no rows we need (schema, BEGIN/COMMIT, PRAGMA assignments).
void exec(sqlite3* db, const char* sql, const std::string& file, const std::string& doing);

class Statement {
 public:
  Statement() = default;
  Statement(sqlite3* db, std::string_view sql, const std::string& file);
  ~Statement();
  Statement(Statement&& o) noexcept : s_(o.s_) { o.s_ = nullptr; }
  Statement& operator=(Statement&& o) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  sqlite3_stmt* get() const { return s_; }

 private:
  sqlite3_stmt* s_ = nullptr;
};

// One execution of a prepared statement. Resets it (and clears bindings) when destroyed. Column accessors are
// valid for the current row only (a blob span until the next step()).
class Query {
 public:
  Query(const Statement& s, const std::string& file, std::string doing);
  ~Query();
  Query(const Query&) = delete;
  Query& operator=(const Query&) = delete;

  Query& bind(int index, std::int64_t v);
  Query& bind(int index, int v) { return bind(index, static_cast<std::int64_t>(v)); }
  Query& bind(int index, double v);
  Query& bind(int index, std::string_view v);
  Query& bind_blob(int index, std::span<const std::uint8_t> v);

  bool step();  // true: a row is available; false: done
  void run();   // steps to completion (statements without result rows)

  int type(int col) const;  // SQLITE_INTEGER, SQLITE_FLOAT, SQLITE_TEXT, SQLITE_BLOB, SQLITE_NULL
  bool is_null(int col) const { return type(col) == SQLITE_NULL; }
  std::int64_t i64(int col) const;
  double real(int col) const;
  std::string text(int col) const;
  std::span<const std::uint8_t> blob(int col) const;

 private:
  sqlite3_stmt* s_;
  const std::string& file_;
  std::string doing_;
};

// BEGIN IMMEDIATE … COMMIT; rolls back when destroyed without commit(). IMMEDIATE takes the write lock at
// once (waiting up to busy_timeout), so that a transaction never fails half-way on a lock upgrade.
class WriteTransaction {
 public:
  WriteTransaction(sqlite3* db, const std::string& file, const std::string& doing);
  ~WriteTransaction();
  WriteTransaction(const WriteTransaction&) = delete;
  WriteTransaction& operator=(const WriteTransaction&) = delete;
  void commit();

 private:
  sqlite3* db_;
  const std::string& file_;
  std::string doing_;
  bool done_ = false;
};

// A read transaction when none is open (so that several statements see one snapshot); nothing inside an
// open transaction (a MapDatabase::ReadSnapshot or a write).
class ReadScope {
 public:
  ReadScope(sqlite3* db, const std::string& file);
  ~ReadScope();
  ReadScope(const ReadScope&) = delete;
  ReadScope& operator=(const ReadScope&) = delete;

 private:
  sqlite3* db_;
  bool active_ = false;
};

}  // namespace wiln::store::detail
