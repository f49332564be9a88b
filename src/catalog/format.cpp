// The query command's three output formats (text table, CSV, JSON), hand-rolled: the rules are
// short and exact (RFC 4180 quoting, JSON string escapes, 17 significant digits).
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <type_traits>

#include "spoutdem/catalog/query.hpp"

namespace spoutdem::catalog {

namespace {

/// Shortest text that reads back to the same double (std::to_chars), with ".0" when it would
/// otherwise look like an integer.
std::string shortest(double v) {
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  std::string s(buf.data(), res.ptr);
  if (std::isfinite(v) && s.find_first_not_of("-0123456789") == std::string::npos) s += ".0";
  return s;
}

std::string int_text(std::int64_t v) {
  return std::to_string(v);
}

/// Display width of UTF-8 text (code points; continuation bytes do not count).
std::size_t width(const std::string& s) {
  return static_cast<std::size_t>(std::count_if(
      s.begin(), s.end(), [](char c) { return (static_cast<unsigned char>(c) & 0xC0) != 0x80; }));
}

struct TableCell {
  std::string text;
  bool right = false;  // numbers are right-aligned
};

TableCell table_cell(const Value& v) {
  return std::visit(
      [](const auto& x) -> TableCell {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, std::monostate>) {
          return {"NULL", false};
        } else if constexpr (std::is_same_v<T, std::int64_t>) {
          return {int_text(x), true};
        } else if constexpr (std::is_same_v<T, double>) {
          return {shortest(x), true};
        } else {
          std::string out;
          out.reserve(x.size());
          for (char c : x) {
            if (c == '\n') {
              out += "\\n";
            } else if (c == '\r') {
              out += "\\r";
            } else if (c == '\t') {
              out += "\\t";
            } else {
              out += c;
            }
          }
          return {out, false};
        }
      },
      v);
}

void pad(std::string& out, std::size_t n) {
  out.append(n, ' ');
}

std::string csv_field(const Value& v) {
  return std::visit(
      [](const auto& x) -> std::string {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, std::monostate>) {
          return {};
        } else if constexpr (std::is_same_v<T, std::int64_t>) {
          return int_text(x);
        } else if constexpr (std::is_same_v<T, double>) {
          return shortest(x);
        } else {
          if (!x.empty() && x.find_first_of("\",\r\n") == std::string::npos) return x;
          std::string out = "\"";
          for (char c : x) {
            if (c == '"') out += '"';
            out += c;
          }
          out += '"';
          return out;
        }
      },
      v);
}

void json_string(std::string& out, const std::string& s) {
  out += '"';
  for (char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20) {
          std::array<char, 8> buf{};
          std::snprintf(buf.data(), buf.size(), "\\u%04x", static_cast<unsigned>(c));
          out += buf.data();
        } else {
          out += ch;
        }
    }
  }
  out += '"';
}

void json_value(std::string& out, const Value& v) {
  std::visit(
      [&out](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, std::monostate>) {
          out += "null";
        } else if constexpr (std::is_same_v<T, std::int64_t>) {
          out += int_text(x);
        } else if constexpr (std::is_same_v<T, double>) {
          if (!std::isfinite(x)) {
            out += "null";
          } else {
            std::array<char, 32> buf{};
            std::snprintf(buf.data(), buf.size(), "%.17g", x);
            out += buf.data();
          }
        } else {
          json_string(out, x);
        }
      },
      v);
}

/// Column names made unique for JSON keys: the second "x" becomes "x:2", and so on.
std::vector<std::string> unique_keys(const std::vector<std::string>& columns) {
  std::map<std::string, int> seen;
  for (const auto& c : columns) seen[c] = 0;
  std::vector<std::string> keys;
  keys.reserve(columns.size());
  for (const auto& c : columns) {
    int& n = seen[c];
    ++n;
    std::string key = n == 1 ? c : c + ":" + std::to_string(n);
    while (n > 1 && std::find(columns.begin(), columns.end(), key) != columns.end()) {
      ++n;
      key = c + ":" + std::to_string(n);
    }
    keys.push_back(std::move(key));
  }
  return keys;
}

}  // namespace

std::string format_table(const QueryResult& result) {
  const std::size_t ncols = result.columns.size();
  std::vector<std::vector<TableCell>> cells;
  cells.reserve(result.rows.size());
  std::vector<std::size_t> widths(ncols);
  for (std::size_t c = 0; c < ncols; ++c) widths[c] = width(result.columns[c]);
  for (const auto& row : result.rows) {
    std::vector<TableCell> line;
    line.reserve(ncols);
    for (std::size_t c = 0; c < ncols && c < row.size(); ++c) {
      line.push_back(table_cell(row[c]));
      widths[c] = std::max(widths[c], width(line.back().text));
    }
    cells.push_back(std::move(line));
  }

  std::string out;
  auto emit_line = [&](auto&& text_of, auto&& right_of) {
    std::string line;
    for (std::size_t c = 0; c < ncols; ++c) {
      if (c > 0) line += "  ";
      const std::string& t = text_of(c);
      const std::size_t gap = widths[c] - std::min(widths[c], width(t));
      if (right_of(c)) {
        pad(line, gap);
        line += t;
      } else {
        line += t;
        pad(line, gap);
      }
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out += line;
    out += '\n';
  };
  if (ncols > 0) {
    emit_line([&](std::size_t c) -> const std::string& { return result.columns[c]; },
              [](std::size_t) { return false; });
    std::vector<std::string> rules(ncols);
    for (std::size_t c = 0; c < ncols; ++c) rules[c].assign(widths[c], '-');
    emit_line([&](std::size_t c) -> const std::string& { return rules[c]; },
              [](std::size_t) { return false; });
    static const std::string kEmpty;
    for (const auto& line : cells) {
      emit_line(
          [&](std::size_t c) -> const std::string& {
            return c < line.size() ? line[c].text : kEmpty;
          },
          [&](std::size_t c) { return c < line.size() && line[c].right; });
    }
  }
  const std::size_t n = result.rows.size();
  out += "(" + std::to_string(n) + (n == 1 ? " row)\n" : " rows)\n");
  return out;
}

std::string format_csv(const QueryResult& result) {
  std::string out;
  for (std::size_t c = 0; c < result.columns.size(); ++c) {
    if (c > 0) out += ',';
    out += csv_field(Value{result.columns[c]});
  }
  out += '\n';
  for (const auto& row : result.rows) {
    for (std::size_t c = 0; c < row.size(); ++c) {
      if (c > 0) out += ',';
      out += csv_field(row[c]);
    }
    out += '\n';
  }
  return out;
}

std::string format_json(const QueryResult& result) {
  if (result.rows.empty()) return "[]\n";
  const std::vector<std::string> keys = unique_keys(result.columns);
  std::string out = "[\n";
  for (std::size_t r = 0; r < result.rows.size(); ++r) {
    const auto& row = result.rows[r];
    out += "  {";
    for (std::size_t c = 0; c < keys.size() && c < row.size(); ++c) {
      if (c > 0) out += ", ";
      json_string(out, keys[c]);
      out += ": ";
      json_value(out, row[c]);
    }
    out += r + 1 < result.rows.size() ? "},\n" : "}\n";
  }
  out += "]\n";
  return out;
}

}  // namespace spoutdem::catalog
