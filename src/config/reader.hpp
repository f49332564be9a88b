// Internal to the config module: ObjectReader walks the raw manifest JSON, tracks the JSON pointer,
// checks types and ranges, refuses unknown keys, fills defaults, and writes the resolved manifest
// as it goes (so defaults appear there without a second list of fields). Issues are collected,
// never thrown, so that one pass reports every problem of a manifest.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "spoutdem/config/manifest.hpp"
#include "spoutdem/core/vec3.hpp"

namespace spoutdem::config::detail {

using Json = nlohmann::json;

/// Values in messages are cut to this many characters (with "..." at the end).
inline constexpr std::size_t kMaxValueChars = 60;

/// Compact JSON text of a value, abbreviated to kMaxValueChars (ASCII only, so the cut is safe).
std::string abbreviate(const Json& value);
/// Canonical text: compact, sorted keys, invalid UTF-8 replaced instead of thrown.
std::string dump(const Json& value);
/// Escapes one JSON pointer token (RFC 6901: '~' -> "~0", '/' -> "~1").
std::string escape_token(std::string_view key);
/// Shortest round-trip-ish text of a number for rule texts ("0.1", "1e-05").
std::string format_number(double v);

/// The problems found so far.
class Issues {
 public:
  void add(std::string pointer, std::string value, std::string rule) {
    list_.push_back({std::move(pointer), std::move(value), std::move(rule)});
  }
  /// A warning: the manifest stays valid (ParsedManifest::warnings).
  void warn(std::string pointer, std::string value, std::string rule) {
    warnings_.push_back({std::move(pointer), std::move(value), std::move(rule)});
  }
  bool empty() const { return list_.empty(); }
  std::size_t size() const { return list_.size(); }
  std::vector<ManifestIssue> take() { return std::move(list_); }
  std::vector<ManifestIssue> take_warnings() { return std::move(warnings_); }

 private:
  std::vector<ManifestIssue> list_;
  std::vector<ManifestIssue> warnings_;
};

/// An interval of allowed numbers; every number must also be finite.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static Range any() { return {}; }
  static Range positive() { return {.lo = 0.0, .lo_open = true}; }
  static Range non_negative() { return {.lo = 0.0}; }
  static Range closed(double a, double b) { return {.lo = a, .hi = b}; }

  bool contains(double v) const;
  std::string rule() const;  ///< "must be > 0", "must be in [0, 1)", ...
};

/// Checks a JSON value against a type and a range; on failure adds an issue and returns nullopt.
std::optional<double> check_number(const Json& v, const std::string& pointer, const Range& range,
                                   Issues& issues);
/// Integers: a float is accepted only with integral value (as JSON Schema 2020-12 does).
std::optional<std::int64_t> check_integer(const Json& v, const std::string& pointer,
                                          std::int64_t lo, std::int64_t hi, Issues& issues);

class ArrayReader;

/// Reads one JSON object. raw == nullptr: the object is absent and every key takes its default.
/// A broken reader (the object was missing though required, or not an object) reads silently:
/// its parent already reported the problem.
class ObjectReader {
 public:
  ObjectReader(const Json* raw, Json& out, std::string pointer, Issues& issues,
               bool broken = false);

  const std::string& pointer() const { return pointer_; }
  std::string child(std::string_view key) const { return pointer_ + "/" + escape_token(key); }
  Issues& issues() { return issues_; }
  bool broken() const { return broken_; }
  /// Whether key is present (and marks it as an allowed key).
  bool has(std::string_view key);

  // Each getter: fallback == nullopt means required. The value (or the default) is echoed into the
  // resolved object; on a problem an issue is added and the fallback (or zero) returned.
  double number(std::string_view key, const Range& range,
                std::optional<double> fallback = std::nullopt);
  std::int64_t integer(std::string_view key, std::int64_t lo, std::int64_t hi,
                       std::optional<std::int64_t> fallback = std::nullopt);
  bool boolean(std::string_view key, std::optional<bool> fallback = std::nullopt);
  std::string string(std::string_view key, std::optional<std::string> fallback = std::nullopt);
  /// Array of exactly three finite numbers.
  Vec3 vec3(std::string_view key, std::optional<Vec3> fallback = std::nullopt);

  /// One of a closed set of names, mapped to an enumerator (optional: fallback is the default).
  template <class E>
  E choice(std::string_view key,
           std::initializer_list<std::pair<std::string_view, std::type_identity_t<E>>> names,
           E fallback);

  /// A nested object; absent and not required: an object of defaults (echoed in resolved).
  ObjectReader object(std::string_view key, bool required = false);
  /// A nested object that may be absent (nothing is echoed then).
  std::optional<ObjectReader> optional_object(std::string_view key);
  /// A required array with at least min_items elements.
  ArrayReader array(std::string_view key, std::size_t min_items);

  /// Accepts a string under key without echoing it ("$schema": an editor hint, not the scene).
  void ignore_string(std::string_view key);
  /// Do not report unknown keys (the set of allowed keys is unknown, e.g. after a bad "kind").
  void skip_unknown_check() { check_unknown_ = false; }
  /// Reports every key of the raw object that no getter asked for. Call once, after reading.
  void finish();

 private:
  /// The raw value of key (nullptr if absent or broken); reports "required" when absent and needed.
  const Json* lookup(std::string_view key, bool required);
  void echo(std::string_view key, Json value);

  const Json* raw_;
  Json& out_;
  std::string pointer_;
  Issues& issues_;
  bool broken_;
  bool check_unknown_ = true;
  std::set<std::string, std::less<>> known_;
};

/// Reads the elements of one JSON array; the resolved array has the same length (pre-sized, so
/// references to its elements stay valid while they are filled).
class ArrayReader {
 public:
  ArrayReader(const Json* raw, Json& out, std::string pointer, Issues& issues, bool broken);
  std::size_t size() const { return raw_ == nullptr ? 0 : raw_->size(); }
  std::string child(std::size_t i) const { return pointer_ + "/" + std::to_string(i); }
  ObjectReader object(std::size_t i);
  double number(std::size_t i, const Range& range);

 private:
  const Json* raw_;
  Json& out_;
  std::string pointer_;
  Issues& issues_;
};

template <class E>
E ObjectReader::choice(
    std::string_view key,
    std::initializer_list<std::pair<std::string_view, std::type_identity_t<E>>> names, E fallback) {
  const Json* v = lookup(key, false);
  if (v == nullptr) {
    for (const auto& [name, value] : names)
      if (fallback == value) echo(key, std::string(name));
    return fallback;
  }
  std::string allowed;
  for (const auto& [name, value] : names) {
    if (v->is_string() && v->get_ref<const std::string&>() == name) {
      echo(key, std::string(name));
      return value;
    }
    allowed += (allowed.empty() ? "\"" : ", \"") + std::string(name) + "\"";
  }
  issues_.add(child(key), abbreviate(*v), "must be one of " + allowed);
  return fallback;
}

}  // namespace spoutdem::config::detail
