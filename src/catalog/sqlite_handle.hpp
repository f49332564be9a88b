// Thin RAII wrappers over the SQLite C API (private to the catalog module): a connection and a
// prepared statement. Failures become RuntimeError naming the file and SQLite's message; a busy
// database (SQLITE_BUSY / SQLITE_LOCKED after the busy timeout) becomes Busy so that callers can
// retry a whole transaction.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "spoutdem/core/error.hpp"

namespace spoutdem::catalog::detail {

/// The database stayed busy past the busy timeout; the enclosing transaction may be retried.
class Busy : public RuntimeError {
 public:
  using RuntimeError::RuntimeError;
};

/// A failing SQLite call; `code` is the extended result code.
class SqliteError : public RuntimeError {
 public:
  SqliteError(const std::string& what, int code) : RuntimeError(what), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

bool is_busy(int rc);

/// One connection. Move-only; closes on destruction.
class Db {
 public:
  Db() = default;
  /// sqlite3_open_v2 with `flags`; extended result codes on.
  Db(const std::filesystem::path& file, int flags);
  ~Db();
  Db(Db&& other) noexcept;
  Db& operator=(Db&& other) noexcept;
  Db(const Db&) = delete;
  Db& operator=(const Db&) = delete;

  sqlite3* get() const { return db_; }
  const std::filesystem::path& file() const { return file_; }

  /// Runs SQL without results (PRAGMA settings, BEGIN, COMMIT, DDL).
  void exec(const char* sql);
  /// Throws Busy or SqliteError for `rc`, naming the file, `context` and SQLite's message.
  [[noreturn]] void fail(int rc, std::string_view context) const;
  /// Rolls back an open transaction, if any; never throws.
  void rollback_quietly() noexcept;

 private:
  sqlite3* db_ = nullptr;
  std::filesystem::path file_;
};

/// One prepared statement. Move-only; finalizes on destruction.
class Stmt {
 public:
  Stmt() = default;
  Stmt(const Db& db, std::string_view sql);
  ~Stmt();
  Stmt(Stmt&& other) noexcept;
  Stmt& operator=(Stmt&& other) noexcept;
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  // Parameters are 1-based. Text is bound without a copy: it must outlive the next step().
  void bind(int index, std::int64_t value);
  void bind(int index, double value);
  void bind(int index, std::string_view text);
  void bind_null(int index);
  /// uint64 as int64; RuntimeError for values of 2^63 or more.
  void bind_id(int index, std::uint64_t value, std::string_view what);

  /// true: a row is available; false: done. Throws Busy / SqliteError.
  bool step();
  /// Steps a statement that returns no rows.
  void run();
  /// sqlite3_changes() of the last step.
  std::int64_t changes() const;
  /// Ready for the next use: reset and bindings cleared (never throws).
  void reset() noexcept;

  int column_count() const;
  int column_type(int col) const;
  std::int64_t column_int64(int col) const;
  double column_double(int col) const;
  std::string column_text(int col) const;
  /// int64 column as uint64; RuntimeError if negative (not written by this module).
  std::uint64_t column_id(int col) const;

  sqlite3_stmt* get() const { return stmt_; }

 private:
  sqlite3* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
  const std::filesystem::path* file_ = nullptr;
};

/// Resets a statement when it leaves scope, so that a reused statement never holds a read lock or
/// stale bindings (also while an exception unwinds).
class StmtUse {
 public:
  explicit StmtUse(Stmt& stmt) : stmt_(stmt) {}
  ~StmtUse() { stmt_.reset(); }
  StmtUse(const StmtUse&) = delete;
  StmtUse& operator=(const StmtUse&) = delete;
  Stmt* operator->() { return &stmt_; }
  Stmt& operator*() { return stmt_; }

 private:
  Stmt& stmt_;
};

}  // namespace spoutdem::catalog::detail
