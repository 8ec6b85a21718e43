#include "wiln/store/sqlite_util.hpp"

#include <utility>

#include "wiln/core/error.hpp"

namespace wiln::store::detail {

void throw_sqlite(sqlite3* db, int rc, const std::string& file, const std::string& doing) {
  const std::string msg = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      throw FileError::whole(file, "the database stayed locked by another connection while " + doing + " (" + msg +
                                       "); another process is writing: retry, or raise store.busy_timeout");
    case SQLITE_CORRUPT:
      throw FileError::whole(file, "the database is damaged (" + msg + ") while " + doing + "; run `wiln map check " +
                                       file + "` for details");
    case SQLITE_NOTADB:
      throw FileError::whole(file, "not a SQLite database (" + msg + ")");
    case SQLITE_READONLY:
      throw FileError::whole(file, "cannot write while " + doing + " (" + msg + ")");
    case SQLITE_FULL:
      throw FileError::whole(file, "disk full while " + doing);
    case SQLITE_CANTOPEN:
      throw FileError::whole(file, "cannot open (" + msg + ")");
    case SQLITE_IOERR:
      throw FileError::whole(file, "input/output error while " + doing + " (" + msg + ")");
    default:
      throw FileError::whole(file, "SQLite error while " + doing + ": " + msg);
  }
}

void exec(sqlite3* db, const char* sql, const std::string& file, const std::string& doing) {
  const int rc = sqlite3_exec(db, sql, nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) throw_sqlite(db, rc, file, doing);
}

Statement::Statement(sqlite3* db, std::string_view sql, const std::string& file) {
  const int rc = sqlite3_prepare_v3(db, sql.data(), static_cast<int>(sql.size()), SQLITE_PREPARE_PERSISTENT, &s_,
                                    nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(s_);
    s_ = nullptr;
    throw_sqlite(db, rc, file, "preparing `" + std::string(sql.substr(0, 60)) + "…`");
  }
}

Statement::~Statement() { sqlite3_finalize(s_); }

Statement& Statement::operator=(Statement&& o) noexcept {
  if (this != &o) {
    sqlite3_finalize(s_);
    s_ = std::exchange(o.s_, nullptr);
  }
  return *this;
}

Query::Query(const Statement& s, const std::string& file, std::string doing)
    : s_(s.get()), file_(file), doing_(std::move(doing)) {}

Query::~Query() {
  sqlite3_reset(s_);
  sqlite3_clear_bindings(s_);
}

Query& Query::bind(int index, std::int64_t v) {
  const int rc = sqlite3_bind_int64(s_, index, v);
  if (rc != SQLITE_OK) throw_sqlite(sqlite3_db_handle(s_), rc, file_, doing_);
  return *this;
}
Query& Query::bind(int index, double v) {
  const int rc = sqlite3_bind_double(s_, index, v);
  if (rc != SQLITE_OK) throw_sqlite(sqlite3_db_handle(s_), rc, file_, doing_);
  return *this;
}
Query& Query::bind(int index, std::string_view v) {
  const int rc = sqlite3_bind_text64(s_, index, v.data(), v.size(), SQLITE_TRANSIENT, SQLITE_UTF8);
  if (rc != SQLITE_OK) throw_sqlite(sqlite3_db_handle(s_), rc, file_, doing_);
  return *this;
}
Query& Query::bind_blob(int index, std::span<const std::uint8_t> v) {
  // SQLITE_STATIC: the caller keeps the bytes alive until the statement has run (inside one call).
  const int rc = sqlite3_bind_blob64(s_, index, v.empty() ? "" : static_cast<const void*>(v.data()), v.size(),
                                     SQLITE_STATIC);
  if (rc != SQLITE_OK) throw_sqlite(sqlite3_db_handle(s_), rc, file_, doing_);
  return *this;
}

bool Query::step() {
  const int rc = sqlite3_step(s_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  throw_sqlite(sqlite3_db_handle(s_), rc, file_, doing_);
}

void Query::run() {
  while (step()) {
  }
}

int Query::type(int col) const { return sqlite3_column_type(s_, col); }
std::int64_t Query::i64(int col) const { return sqlite3_column_int64(s_, col); }
double Query::real(int col) const { return sqlite3_column_double(s_, col); }
std::string Query::text(int col) const {
  const auto* p = sqlite3_column_text(s_, col);
  const int n = sqlite3_column_bytes(s_, col);
  return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(n)) : std::string();
}
std::span<const std::uint8_t> Query::blob(int col) const {
  const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(s_, col));
  const int n = sqlite3_column_bytes(s_, col);
  return p ? std::span<const std::uint8_t>(p, static_cast<std::size_t>(n)) : std::span<const std::uint8_t>();
}

WriteTransaction::WriteTransaction(sqlite3* db, const std::string& file, const std::string& doing)
    : db_(db), file_(file), doing_(doing) {
  exec(db_, "BEGIN IMMEDIATE", file_, doing_);
}

WriteTransaction::~WriteTransaction() {
  if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
}

void WriteTransaction::commit() {
  exec(db_, "COMMIT", file_, doing_);
  done_ = true;
}

ReadScope::ReadScope(sqlite3* db, const std::string& file) : db_(db) {
  if (sqlite3_get_autocommit(db_)) {
    exec(db_, "BEGIN", file, "starting a read");
    active_ = true;
  }
}

ReadScope::~ReadScope() {
  if (active_) sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr);
}

}  // namespace wiln::store::detail
