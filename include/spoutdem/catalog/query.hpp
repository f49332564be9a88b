// Read-only SQL over a catalogue file (the engine of `spoutdem query`) and the three output formats
// of the command line. Values carry SQLite's dynamic type per cell; no units are added or removed
// (columns keep their SI names).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <variant>
#include <vector>

namespace spoutdem::catalog {

/// One cell: NULL, INTEGER, REAL or TEXT. A BLOB cell becomes TEXT in SQL literal form (X'0A1B').
using Value = std::variant<std::monostate, std::int64_t, double, std::string>;

struct QueryResult {
  std::vector<std::string> columns;
  std::vector<std::vector<Value>> rows;
};

/// Runs one read-only statement. The file is opened with SQLITE_OPEN_READONLY (while writers keep
/// working: WAL readers see the last commit). InputError (CLI exit 2) when: the file does not exist
/// ("no catalogue ..."); the SQL has a syntax or name error (SQLite's message is in the error); it
/// holds no statement or more than one (one trailing ';' and comments are fine); the statement
/// would write (sqlite3_stmt_readonly() is false: INSERT, UPDATE, DELETE, DROP, CREATE, VACUUM,
/// ...: "write statements are refused: ..."); it is ATTACH or DETACH, or a PRAGMA that sets a
/// value; or it fails while running because of the SQL itself (e.g. integer overflow). I/O failures
/// are RuntimeError.
QueryResult query_readonly(const std::filesystem::path& file, const std::string& sql);

/// Aligned text table: header, a rule, the rows (numbers right-aligned, NULL shown as NULL, line
/// breaks in text shown as \n), then "(N rows)". Doubles in their shortest exact form.
std::string format_table(const QueryResult& result);
/// RFC 4180 CSV: a header record, fields quoted when they hold '"', ',', CR or LF (quotes doubled),
/// records ended by LF. NULL is an empty field, an empty string is "". Doubles in their shortest
/// exact form (they read back bit for bit).
std::string format_csv(const QueryResult& result);
/// JSON: an array of objects, keys in column order (a repeated column name gets ":2", ":3", ...).
/// Doubles with 17 significant digits (exact on reading back); NULL, and the non-finite doubles
/// JSON cannot express, are null.
std::string format_json(const QueryResult& result);

}  // namespace spoutdem::catalog
