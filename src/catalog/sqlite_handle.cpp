#include "sqlite_handle.hpp"

#include <limits>
#include <utility>

namespace spoutdem::catalog::detail {

bool is_busy(int rc) {
  const int primary = rc & 0xff;
  return primary == SQLITE_BUSY || primary == SQLITE_LOCKED;
}

namespace {
std::string describe(const std::filesystem::path& file, std::string_view context, sqlite3* db,
                     int rc) {
  std::string msg = "catalogue " + file.string() + ": " + std::string(context) + ": ";
  msg += db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  return msg;
}
}  // namespace

// ---- Db -----------------------------------------------------------------------------------------

Db::Db(const std::filesystem::path& file, int flags) : file_(file) {
  const int rc = sqlite3_open_v2(file.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    const std::string msg = describe(file_, "cannot open", db_, rc);
    sqlite3_close(db_);
    db_ = nullptr;
    throw SqliteError(msg, rc);
  }
  sqlite3_extended_result_codes(db_, 1);
}

Db::~Db() {
  // Every Stmt is finalized before its Db (members are declared in that order), so this succeeds.
  if (db_ != nullptr) sqlite3_close(db_);
}

Db::Db(Db&& other) noexcept
    : db_(std::exchange(other.db_, nullptr)), file_(std::move(other.file_)) {}

Db& Db::operator=(Db&& other) noexcept {
  if (this != &other) {
    if (db_ != nullptr) sqlite3_close(db_);
    db_ = std::exchange(other.db_, nullptr);
    file_ = std::move(other.file_);
  }
  return *this;
}

void Db::exec(const char* sql) {
  const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) fail(rc, sql);
}

void Db::fail(int rc, std::string_view context) const {
  const std::string msg = describe(file_, context, db_, rc);
  if (is_busy(rc)) throw Busy(msg);
  throw SqliteError(msg, rc);
}

void Db::rollback_quietly() noexcept {
  if (db_ != nullptr && sqlite3_get_autocommit(db_) == 0) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
}

// ---- Stmt ---------------------------------------------------------------------------------------

Stmt::Stmt(const Db& db, std::string_view sql) : db_(db.get()), file_(&db.file()) {
  const int rc = sqlite3_prepare_v3(db_, sql.data(), static_cast<int>(sql.size()),
                                    SQLITE_PREPARE_PERSISTENT, &stmt_, nullptr);
  if (rc != SQLITE_OK) db.fail(rc, "prepare " + std::string(sql));
}

Stmt::~Stmt() {
  if (stmt_ != nullptr) sqlite3_finalize(stmt_);
}

Stmt::Stmt(Stmt&& other) noexcept
    : db_(std::exchange(other.db_, nullptr)),
      stmt_(std::exchange(other.stmt_, nullptr)),
      file_(std::exchange(other.file_, nullptr)) {}

Stmt& Stmt::operator=(Stmt&& other) noexcept {
  if (this != &other) {
    if (stmt_ != nullptr) sqlite3_finalize(stmt_);
    db_ = std::exchange(other.db_, nullptr);
    stmt_ = std::exchange(other.stmt_, nullptr);
    file_ = std::exchange(other.file_, nullptr);
  }
  return *this;
}

namespace {
[[noreturn]] void stmt_fail(sqlite3* db, sqlite3_stmt* stmt, const std::filesystem::path* file,
                            int rc) {
  const char* sql = sqlite3_sql(stmt);
  const std::string msg = describe(file != nullptr ? *file : std::filesystem::path("?"),
                                   sql != nullptr ? sql : "statement", db, rc);
  if (is_busy(rc)) throw Busy(msg);
  throw SqliteError(msg, rc);
}
}  // namespace

void Stmt::bind(int index, std::int64_t value) {
  const int rc = sqlite3_bind_int64(stmt_, index, value);
  if (rc != SQLITE_OK) stmt_fail(db_, stmt_, file_, rc);
}

void Stmt::bind(int index, double value) {
  const int rc = sqlite3_bind_double(stmt_, index, value);
  if (rc != SQLITE_OK) stmt_fail(db_, stmt_, file_, rc);
}

void Stmt::bind(int index, std::string_view text) {
  // A null destructor is SQLITE_STATIC: no copy; the caller keeps the text alive over step().
  const int rc = sqlite3_bind_text64(stmt_, index, text.data(), text.size(), nullptr, SQLITE_UTF8);
  if (rc != SQLITE_OK) stmt_fail(db_, stmt_, file_, rc);
}

void Stmt::bind_null(int index) {
  const int rc = sqlite3_bind_null(stmt_, index);
  if (rc != SQLITE_OK) stmt_fail(db_, stmt_, file_, rc);
}

void Stmt::bind_id(int index, std::uint64_t value, std::string_view what) {
  if (value > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    throw RuntimeError("catalogue: " + std::string(what) + " " + std::to_string(value) +
                       " does not fit the catalogue's 63-bit ids");
  }
  bind(index, static_cast<std::int64_t>(value));
}

bool Stmt::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  stmt_fail(db_, stmt_, file_, rc);
}

void Stmt::run() {
  while (step()) {
  }
}

std::int64_t Stmt::changes() const {
  return sqlite3_changes64(db_);
}

void Stmt::reset() noexcept {
  if (stmt_ != nullptr) {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
}

int Stmt::column_count() const {
  return sqlite3_column_count(stmt_);
}
int Stmt::column_type(int col) const {
  return sqlite3_column_type(stmt_, col);
}
std::int64_t Stmt::column_int64(int col) const {
  return sqlite3_column_int64(stmt_, col);
}
double Stmt::column_double(int col) const {
  return sqlite3_column_double(stmt_, col);
}

std::string Stmt::column_text(int col) const {
  const unsigned char* text = sqlite3_column_text(stmt_, col);
  const int bytes = sqlite3_column_bytes(stmt_, col);
  if (text == nullptr) return {};
  return std::string(reinterpret_cast<const char*>(text), static_cast<std::size_t>(bytes));
}

std::uint64_t Stmt::column_id(int col) const {
  const std::int64_t v = column_int64(col);
  if (v < 0) {
    throw RuntimeError("catalogue " + (file_ != nullptr ? file_->string() : std::string("?")) +
                       ": negative id " + std::to_string(v) + " in column " +
                       sqlite3_column_name(stmt_, col));
  }
  return static_cast<std::uint64_t>(v);
}

}  // namespace spoutdem::catalog::detail
