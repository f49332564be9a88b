// parse_manifest: JSON text -> (duplicate-key check) -> --set overrides -> typed read with defaults
// (scene.cpp) -> semantic checks (checks.cpp) -> canonical resolved JSON and its SHA-256.
#include "spoutdem/config/manifest.hpp"

#include <algorithm>
#include <fstream>
#include <functional>
#include <set>
#include <utility>

#include "reader.hpp"
#include "scene.hpp"
#include "spoutdem/core/hash.hpp"

namespace spoutdem::config {
namespace {

using detail::abbreviate;
using detail::escape_token;
using detail::Issues;
using detail::Json;

std::string issue_line(const ManifestIssue& issue) {
  std::string line = issue.pointer.empty() ? std::string("(document)") : issue.pointer;
  if (!issue.value.empty()) line += ": " + issue.value;
  return line + ": " + issue.rule;
}

// InputError's what() is "where: rule"; with where = source this makes what() exactly the lines
// "source: pointer: value: rule", one per issue.
std::string joined_lines(const std::string& source, const std::vector<ManifestIssue>& issues) {
  if (issues.empty()) return "manifest refused";
  std::string out = issue_line(issues.front());
  for (std::size_t i = 1; i < issues.size(); ++i)
    out += "\n" + source + ": " + issue_line(issues[i]);
  return out;
}

/// Bytes outside printable ASCII as \xHH, so that a message is valid UTF-8 whatever it quotes.
std::string printable(const std::string& text) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c < 0x7f) {
      out += ch;
    } else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xf];
    }
  }
  return out;
}

/// Splits a JSON pointer into unescaped tokens; false if it is malformed (RFC 6901).
bool split_pointer(std::string_view pointer, std::vector<std::string>& tokens) {
  tokens.clear();
  if (pointer.empty() || pointer.front() != '/') return false;
  std::string token;
  for (std::size_t i = 1; i <= pointer.size(); ++i) {
    if (i == pointer.size() || pointer[i] == '/') {
      tokens.push_back(std::move(token));
      token.clear();
    } else if (pointer[i] == '~') {
      if (i + 1 >= pointer.size() || (pointer[i + 1] != '0' && pointer[i + 1] != '1')) return false;
      token += pointer[i + 1] == '0' ? '~' : '/';
      ++i;
    } else {
      token += pointer[i];
    }
  }
  return true;
}

/// An array index token ("0", "12"; no sign, no leading zero) below size.
bool index_token(const std::string& token, std::size_t size, std::size_t& index) {
  if (token.empty() || token.size() > 9 || (token.size() > 1 && token[0] == '0')) return false;
  index = 0;
  for (const char c : token) {
    if (c < '0' || c > '9') return false;
    index = 10 * index + static_cast<std::size_t>(c - '0');
  }
  return index < size;
}

/// Thrown by PathTracker when arrays and objects nest deeper than its limit: the parse stops
/// there, before any recursive reader (copy, dump) sees the document.
struct TooDeep {
  std::string pointer;
};

/// Parser callback that tracks the JSON pointer of the value being read. It reports duplicate
/// object keys (nlohmann, like most parsers, would silently keep the last value), names the
/// value at which a number overflow (1e999) aborted the parse, and stops the parse (TooDeep) at
/// the first array or object nested deeper than max_depth. prefix is prepended to every pointer
/// (the --set pointer when a --set value is parsed).
class PathTracker {
 public:
  PathTracker(Issues& issues, int max_depth, std::string prefix = {})
      : issues_(issues), max_depth_(max_depth), prefix_(std::move(prefix)) {}

  bool operator()(int depth, Json::parse_event_t event, Json& parsed) {
    switch (event) {
      case Json::parse_event_t::object_start:
      case Json::parse_event_t::array_start:
        // depth counts the containers already open around this one.
        if (depth + 1 > max_depth_) throw TooDeep{pointer()};
        element_starts();
        stack_.push_back(Frame{.is_object = event == Json::parse_event_t::object_start,
                               .keys = {},
                               .key = {},
                               .index = -1});
        break;
      case Json::parse_event_t::key: {
        Frame& f = stack_.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second) {
          issues_.add(pointer(), "", "duplicate key (a JSON reader keeps only one of the values)");
        }
        break;
      }
      case Json::parse_event_t::object_end:
      case Json::parse_event_t::array_end:
        stack_.pop_back();
        break;
      case Json::parse_event_t::value:
        element_starts();
        break;
    }
    return true;
  }

  /// The pointer of the value being read: after its key, before its value event (so in an
  /// array, the element after the last one counted).
  std::string pointer() const {
    std::string p = prefix_;
    for (std::size_t i = 0; i < stack_.size(); ++i) {
      const Frame& f = stack_[i];
      const long index = f.index + (i + 1 == stack_.size() ? 1 : 0);
      p += "/" + (f.is_object ? escape_token(f.key) : std::to_string(index));
    }
    return p;
  }

 private:
  struct Frame {
    bool is_object = true;
    std::set<std::string> keys;
    std::string key;
    long index = -1;  ///< arrays: the last element that has started
  };
  void element_starts() {
    if (!stack_.empty() && !stack_.back().is_object) ++stack_.back().index;
  }

  Issues& issues_;
  int max_depth_;
  std::string prefix_;
  std::vector<Frame> stack_;
};

/// The rule of a TooDeep refusal; it names the limit.
std::string too_deep_rule() {
  return "arrays and objects nest more than " + std::to_string(kMaxNestingDepth) +
         " levels deep here (the limit is " + std::to_string(kMaxNestingDepth) +
         "; a manifest needs 5)";
}

void apply_override(Json& doc, const Override& o, Issues& issues) {
  std::vector<std::string> tokens;
  if (!split_pointer(o.pointer, tokens)) {
    issues.add(o.pointer, "", "--set: not a JSON pointer (it must start with '/')");
    return;
  }
  // VALUE is JSON if it parses, otherwise the text as a JSON string. The value lands at the
  // pointer's depth, so the nesting it may bring is what the pointer leaves of the limit.
  Json value;
  Issues value_issues;  // duplicate keys inside VALUE; kept only if VALUE is JSON
  const int room = std::max(0, kMaxNestingDepth - static_cast<int>(tokens.size()));
  PathTracker tracker(value_issues, room, o.pointer);
  try {
    value = Json::parse(o.value, std::ref(tracker));
    for (auto& issue : value_issues.take())
      issues.add(std::move(issue.pointer), std::move(issue.value), std::move(issue.rule));
  } catch (const Json::parse_error&) {
    value = Json(o.value);
  } catch (const Json::out_of_range&) {  // 1e999: nlohmann refuses numbers beyond double
    issues.add(o.pointer, abbreviate(Json(o.value)), "must be a finite number");
    return;
  } catch (const TooDeep& e) {
    issues.add(e.pointer, "", "--set: " + too_deep_rule());
    return;
  }
  try {
    (void)value.dump();
  } catch (const Json::type_error&) {
    issues.add(o.pointer, abbreviate(value), "--set: the value is not valid UTF-8");
    return;
  }
  Json* node = &doc;
  std::string walked;
  for (std::size_t i = 0; i + 1 < tokens.size(); ++i) {
    const std::string& t = tokens[i];
    std::size_t index = 0;
    if (node->is_object() && node->contains(t)) {
      node = &(*node)[t];
    } else if (node->is_array() && index_token(t, node->size(), index)) {
      node = &(*node)[index];
    } else {
      issues.add(o.pointer, abbreviate(value),
                 "--set: cannot apply: " + walked + "/" + escape_token(t) +
                     " does not exist in the manifest");
      return;
    }
    walked += "/" + escape_token(t);
  }
  std::size_t index = 0;
  if (node->is_object()) {
    (*node)[tokens.back()] = std::move(value);
  } else if (node->is_array() && index_token(tokens.back(), node->size(), index)) {
    (*node)[index] = std::move(value);
  } else {
    issues.add(
        o.pointer, abbreviate(value),
        "--set: cannot apply: " + (walked.empty() ? std::string("the document") : walked) +
            (node->is_array() ? " has no element " : " is not an object, so it has no key ") +
            escape_token(tokens.back()));
  }
}

[[noreturn]] void refuse(std::string_view source, Issues& issues) {
  throw ManifestError(std::string(source), issues.take());
}

}  // namespace

ManifestError::ManifestError(std::string source, std::vector<ManifestIssue> issues)
    : InputError(source, "", joined_lines(source, issues)),
      source_(std::move(source)),
      issues_(std::move(issues)) {}

Override parse_override(std::string_view text) {
  const auto eq = text.find('=');
  if (eq == std::string_view::npos) {
    throw InputError("--set", abbreviate(Json(std::string(text))),
                     "expected POINTER=VALUE, e.g. /numerics/flow_dt_s=5e-5");
  }
  Override o{std::string(text.substr(0, eq)), std::string(text.substr(eq + 1))};
  std::vector<std::string> tokens;
  if (!split_pointer(o.pointer, tokens)) {
    throw InputError("--set", abbreviate(Json(o.pointer)),
                     "not a JSON pointer: it must start with '/' and escape '~' as ~0, '/' as ~1 "
                     "(e.g. /run/end_time_s)");
  }
  return o;
}

ParsedManifest parse_manifest(std::string_view text, std::string_view source,
                              const std::vector<Override>& overrides) {
  Issues issues;
  Json raw;
  PathTracker tracker(issues, kMaxNestingDepth);
  try {
    raw = Json::parse(text.begin(), text.end(), std::ref(tracker));
  } catch (const TooDeep& e) {
    Issues deep;  // the rest of the document is unread: this is its only issue
    deep.add(e.pointer, "", too_deep_rule() + "; the rest of the document is not read");
    refuse(source, deep);
  } catch (const Json::parse_error& e) {
    std::string what = e.what();
    if (const auto pos = what.find("] "); pos != std::string::npos) what = what.substr(pos + 2);
    what = printable(what);  // nlohmann quotes the bytes last read, which may be invalid UTF-8
    Issues syntax;           // a document that does not parse has exactly one issue
    syntax.add("", "", "not valid JSON (byte " + std::to_string(e.byte) + "): " + what);
    refuse(source, syntax);
  } catch (const Json::out_of_range& e) {
    // "number overflow parsing '1e999'": the number is beyond double, i.e. infinite.
    std::string what = e.what();
    std::string literal;
    if (const auto a = what.find('\''), b = what.rfind('\''); a != std::string::npos && b > a)
      literal = what.substr(a + 1, b - a - 1);
    Issues overflow;
    overflow.add(tracker.pointer(), literal, "must be a finite number");
    refuse(source, overflow);
  }
  if (!raw.is_object()) {
    issues.add("", abbreviate(raw), "a manifest must be a JSON object");
    refuse(source, issues);
  }
  for (const Override& o : overrides) apply_override(raw, o, issues);

  Json resolved = Json::object();
  detail::ObjectReader root(&raw, resolved, "", issues);
  JobConfig job = detail::read_job(root);
  root.finish();
  if (issues.empty()) detail::check_scene(job, issues);
  if (!issues.empty()) refuse(source, issues);

  ParsedManifest out;
  out.warnings = issues.take_warnings();
  out.config = std::move(job);
  out.resolved_json = detail::dump(resolved);
  out.sha256 = sha256_hex(out.resolved_json);
  return out;
}

ParsedManifest load_manifest(const std::filesystem::path& file,
                             const std::vector<Override>& overrides) {
  const std::string source = file.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    Issues issues;
    issues.add("", "", std::filesystem::exists(file, ec) ? "not a regular file" : "no such file");
    refuse(source, issues);
  }
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  std::string text;
  const std::streamoff size = in ? static_cast<std::streamoff>(in.tellg()) : -1;
  if (size >= 0) {
    text.resize(static_cast<std::size_t>(size));
    in.seekg(0);
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
  }
  if (size < 0 || !in) {
    Issues issues;
    issues.add("", "", "cannot read the file");
    refuse(source, issues);
  }
  return parse_manifest(text, source, overrides);
}

}  // namespace spoutdem::config
