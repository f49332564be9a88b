#include <sqlite3.h>

#include <array>
#include <cstring>
#include <string>
#include <string_view>

#include "spoutdem/catalog/query.hpp"
#include "spoutdem/core/error.hpp"
#include "sqlite_handle.hpp"

namespace spoutdem::catalog {

namespace {

constexpr int kBusyTimeoutMs = 30'000;

/// PRAGMAs that take an argument yet only read (the rest, with an argument, set something).
constexpr std::array<std::string_view, 10> kReadingPragmas = {
    "table_info",       "table_xinfo",       "index_info",      "index_xinfo", "index_list",
    "foreign_key_list", "foreign_key_check", "integrity_check", "quick_check", "table_list"};

/// Why the authorizer refused, for the error message.
struct Refusal {
  std::string reason;
};

int authorize(void* user, int action, const char* arg1, const char* arg2, const char* /*db*/,
              const char* /*trigger*/) {
  auto* refusal = static_cast<Refusal*>(user);
  if (action == SQLITE_ATTACH || action == SQLITE_DETACH) {
    refusal->reason =
        "write statements are refused: ATTACH and DETACH are not available (the "
        "query command reads this catalogue only)";
    return SQLITE_DENY;
  }
  if (action == SQLITE_PRAGMA && arg2 != nullptr) {
    const std::string_view name = arg1 != nullptr ? arg1 : "";
    for (std::string_view ok : kReadingPragmas) {
      if (name == ok) return SQLITE_OK;
    }
    refusal->reason = "write statements are refused: PRAGMA " + std::string(name) +
                      " with a value changes settings";
    return SQLITE_DENY;
  }
  return SQLITE_OK;
}

bool only_blank(std::string_view text) {
  for (char c : text) {
    if (c != ' ' && c != '\t' && c != '\n' && c != '\r' && c != '\f' && c != '\v' && c != ';') {
      return false;
    }
  }
  return true;
}

Value blob_value(const void* data, int bytes) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out = "X'";
  const auto* p = static_cast<const unsigned char*>(data);
  for (int i = 0; i < bytes; ++i) {
    out += kHex[p[i] >> 4];
    out += kHex[p[i] & 0xf];
  }
  out += '\'';
  return out;
}

/// The catalogue opened read-only, with the service's busy timeout; InputError where there is none.
detail::Db open_readonly(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    throw InputError(file.string(), "",
                     "no catalogue here: the root has no catalog.sqlite yet (submit or run a job "
                     "under this root first, or pass --root)");
  }
  detail::Db db(file, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX);
  sqlite3_busy_timeout(db.get(), kBusyTimeoutMs);
  return db;
}

/// Prepares the first statement of sql, skipping empty ones (";", comments); *rest: where the text
/// after it begins. InputError for bad SQL, a refused statement or none.
sqlite3_stmt* prepare_first(const detail::Db& db, const std::string& sql, const Refusal& refusal,
                            const char** rest) {
  const char* begin = sql.data();
  const char* const end = sql.data() + sql.size();
  sqlite3_stmt* raw = nullptr;
  while (raw == nullptr && begin < end) {
    const char* tail = nullptr;
    const int rc = sqlite3_prepare_v2(db.get(), begin, static_cast<int>(end - begin), &raw, &tail);
    if (rc != SQLITE_OK) {
      if ((rc & 0xff) == SQLITE_AUTH && !refusal.reason.empty()) {
        throw InputError("query", sql, refusal.reason);
      }
      if ((rc & 0xff) == SQLITE_ERROR || (rc & 0xff) == SQLITE_AUTH) {
        throw InputError("query", sql, sqlite3_errmsg(db.get()));
      }
      db.fail(rc, "query");
    }
    if (tail == begin) break;
    begin = tail;
  }
  if (raw == nullptr) throw InputError("query", sql, "no SQL statement");
  *rest = begin;
  return raw;
}

/// Anything from `begin` on must be blank, ';' or comments: one statement per query (InputError).
void refuse_more_statements(const detail::Db& db, const std::string& sql, const char* begin) {
  const char* const end = sql.data() + sql.size();
  while (begin < end &&
         !only_blank(std::string_view(begin, static_cast<std::size_t>(end - begin)))) {
    sqlite3_stmt* next = nullptr;
    const char* tail = nullptr;
    const int rc = sqlite3_prepare_v2(db.get(), begin, static_cast<int>(end - begin), &next, &tail);
    if (next != nullptr) sqlite3_finalize(next);
    if (rc != SQLITE_OK || next != nullptr) {
      throw InputError(
          "query", sql,
          "only one statement is allowed; found more after the first: " + std::string(begin, end));
    }
    if (tail == begin) break;
    begin = tail;
  }
}

std::vector<std::string> column_names(sqlite3_stmt* raw) {
  std::vector<std::string> out;
  const int ncols = sqlite3_column_count(raw);
  out.reserve(static_cast<std::size_t>(ncols));
  for (int c = 0; c < ncols; ++c) {
    const char* name = sqlite3_column_name(raw, c);
    out.emplace_back(name != nullptr ? name : "");
  }
  return out;
}

/// Steps to the next row: true for a row, false when done. A failing step is InputError where the
/// query is to blame (the authorizer's reason, or SQLite's message), else the Db's error.
bool next_row(const detail::Db& db, sqlite3_stmt* raw, const std::string& sql,
              const Refusal& refusal) {
  const int rc = sqlite3_step(raw);
  if (rc == SQLITE_DONE) return false;
  if (rc != SQLITE_ROW) {
    const int primary = rc & 0xff;
    if (primary == SQLITE_ERROR || primary == SQLITE_AUTH || primary == SQLITE_RANGE ||
        primary == SQLITE_MISMATCH || primary == SQLITE_TOOBIG) {
      throw InputError("query", sql,
                       !refusal.reason.empty() ? refusal.reason : sqlite3_errmsg(db.get()));
    }
    db.fail(rc, "query");
  }
  return true;
}

/// The values of the current row, each as SQLite typed it.
std::vector<Value> row_values(sqlite3_stmt* raw, int ncols) {
  std::vector<Value> row;
  row.reserve(static_cast<std::size_t>(ncols));
  for (int c = 0; c < ncols; ++c) {
    switch (sqlite3_column_type(raw, c)) {
      case SQLITE_INTEGER:
        row.emplace_back(static_cast<std::int64_t>(sqlite3_column_int64(raw, c)));
        break;
      case SQLITE_FLOAT:
        row.emplace_back(sqlite3_column_double(raw, c));
        break;
      case SQLITE_TEXT: {
        const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(raw, c));
        const int bytes = sqlite3_column_bytes(raw, c);
        row.emplace_back(std::string(text, static_cast<std::size_t>(bytes)));
        break;
      }
      case SQLITE_BLOB: {
        const void* data = sqlite3_column_blob(raw, c);
        row.push_back(blob_value(data, sqlite3_column_bytes(raw, c)));
        break;
      }
      default:
        row.emplace_back(std::monostate{});
        break;
    }
  }
  return row;
}

}  // namespace

QueryResult query_readonly(const std::filesystem::path& file, const std::string& sql) {
  const detail::Db db = open_readonly(file);
  Refusal refusal;
  sqlite3_set_authorizer(db.get(), authorize, &refusal);
  const char* rest = nullptr;
  sqlite3_stmt* raw = prepare_first(db, sql, refusal, &rest);
  struct Finalize {
    sqlite3_stmt* s;
    ~Finalize() { sqlite3_finalize(s); }
  } finalize{raw};
  refuse_more_statements(db, sql, rest);
  if (sqlite3_stmt_readonly(raw) == 0) {
    throw InputError("query", sql,
                     "write statements are refused: the query command reads the catalogue only "
                     "(open it with sqlite3 to change it)");
  }

  QueryResult result;
  result.columns = column_names(raw);
  const auto ncols = static_cast<int>(result.columns.size());
  while (next_row(db, raw, sql, refusal)) result.rows.push_back(row_values(raw, ncols));
  return result;
}

}  // namespace spoutdem::catalog
