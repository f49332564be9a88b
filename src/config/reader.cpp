#include "reader.hpp"

#include <charconv>
#include <cmath>

namespace spoutdem::config::detail {

std::string dump(const Json& value) {
  return value.dump(-1, ' ', false, Json::error_handler_t::replace);
}

std::string abbreviate(const Json& value) {
  // ensure_ascii: every character is one byte, so cutting cannot split a UTF-8 sequence.
  std::string text = value.dump(-1, ' ', true, Json::error_handler_t::replace);
  if (text.size() > kMaxValueChars) text = text.substr(0, kMaxValueChars - 3) + "...";
  return text;
}

std::string escape_token(std::string_view key) {
  std::string out;
  out.reserve(key.size());
  for (const char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

std::string format_number(double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

bool Range::contains(double v) const {
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Range::rule() const {
  const bool has_lo = std::isfinite(lo);
  const bool has_hi = std::isfinite(hi);
  if (has_lo && has_hi) {
    return std::string("must be in ") + (lo_open ? "(" : "[") + format_number(lo) + ", " +
           format_number(hi) + (hi_open ? ")" : "]");
  }
  if (has_lo) return std::string("must be ") + (lo_open ? "> " : ">= ") + format_number(lo);
  if (has_hi) return std::string("must be ") + (hi_open ? "< " : "<= ") + format_number(hi);
  return "must be a finite number";
}

std::optional<double> check_number(const Json& v, const std::string& pointer, const Range& range,
                                   Issues& issues) {
  if (!v.is_number()) {
    issues.add(pointer, abbreviate(v), "must be a number");
    return std::nullopt;
  }
  const double d = v.get<double>();
  if (!std::isfinite(d)) {
    issues.add(pointer, abbreviate(v), "must be a finite number");
    return std::nullopt;
  }
  if (!range.contains(d)) {
    issues.add(pointer, abbreviate(v), range.rule());
    return std::nullopt;
  }
  return d;
}

std::optional<std::int64_t> check_integer(const Json& v, const std::string& pointer,
                                          std::int64_t lo, std::int64_t hi, Issues& issues) {
  const std::string range_rule =
      hi == std::numeric_limits<std::int64_t>::max()
          ? "must be an integer >= " + std::to_string(lo)
          : "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (!v.is_number()) {
    issues.add(pointer, abbreviate(v), "must be an integer");
    return std::nullopt;
  }
  std::int64_t i = 0;
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      issues.add(pointer, abbreviate(v), range_rule);
      return std::nullopt;
    }
    i = static_cast<std::int64_t>(u);
  } else if (v.is_number_integer()) {
    i = v.get<std::int64_t>();
  } else {
    const double d = v.get<double>();
    if (!std::isfinite(d)) {
      issues.add(pointer, abbreviate(v), "must be a finite number");
      return std::nullopt;
    }
    if (d != std::floor(d)) {
      issues.add(pointer, abbreviate(v), "must be an integer");
      return std::nullopt;
    }
    // [-2^63, 2^63) is exactly the doubles that convert to int64 without overflow.
    if (!(d >= -9223372036854775808.0 && d < 9223372036854775808.0)) {
      issues.add(pointer, abbreviate(v), range_rule);
      return std::nullopt;
    }
    i = static_cast<std::int64_t>(d);
  }
  if (i < lo || i > hi) {
    issues.add(pointer, abbreviate(v), range_rule);
    return std::nullopt;
  }
  return i;
}

// ObjectReader ------------------------------------------------------------------------------------

ObjectReader::ObjectReader(const Json* raw, Json& out, std::string pointer, Issues& issues,
                           bool broken)
    : raw_(raw), out_(out), pointer_(std::move(pointer)), issues_(issues), broken_(broken) {
  if (!broken_ && raw_ != nullptr && !raw_->is_object()) {
    issues_.add(pointer_, abbreviate(*raw_), "must be an object");
    broken_ = true;
  }
  if (broken_) {
    raw_ = nullptr;
  } else if (!out_.is_object()) {
    out_ = Json::object();
  }
}

bool ObjectReader::has(std::string_view key) {
  known_.emplace(key);
  return raw_ != nullptr && raw_->contains(std::string(key));
}

const Json* ObjectReader::lookup(std::string_view key, bool required) {
  known_.emplace(key);
  if (broken_) return nullptr;
  if (raw_ != nullptr) {
    const auto it = raw_->find(std::string(key));
    if (it != raw_->end()) return &*it;
  }
  if (required) issues_.add(child(key), "", "required key is missing");
  return nullptr;
}

void ObjectReader::echo(std::string_view key, Json value) {
  if (!broken_) out_[std::string(key)] = std::move(value);
}

double ObjectReader::number(std::string_view key, const Range& range,
                            std::optional<double> fallback) {
  const Json* v = lookup(key, !fallback.has_value());
  if (v == nullptr) {
    if (fallback) echo(key, *fallback);
    return fallback.value_or(0.0);
  }
  const auto d = check_number(*v, child(key), range, issues_);
  if (!d) return fallback.value_or(0.0);
  echo(key, *d);
  return *d;
}

std::int64_t ObjectReader::integer(std::string_view key, std::int64_t lo, std::int64_t hi,
                                   std::optional<std::int64_t> fallback) {
  const Json* v = lookup(key, !fallback.has_value());
  if (v == nullptr) {
    if (fallback) echo(key, *fallback);
    return fallback.value_or(lo);
  }
  const auto i = check_integer(*v, child(key), lo, hi, issues_);
  if (!i) return fallback.value_or(lo);
  echo(key, *i);
  return *i;
}

bool ObjectReader::boolean(std::string_view key, std::optional<bool> fallback) {
  const Json* v = lookup(key, !fallback.has_value());
  if (v == nullptr) {
    if (fallback) echo(key, *fallback);
    return fallback.value_or(false);
  }
  if (!v->is_boolean()) {
    issues_.add(child(key), abbreviate(*v), "must be true or false");
    return fallback.value_or(false);
  }
  echo(key, v->get<bool>());
  return v->get<bool>();
}

std::string ObjectReader::string(std::string_view key, std::optional<std::string> fallback) {
  const Json* v = lookup(key, !fallback.has_value());
  if (v == nullptr) {
    if (fallback) echo(key, *fallback);
    return fallback.value_or(std::string());
  }
  if (!v->is_string()) {
    issues_.add(child(key), abbreviate(*v), "must be a string");
    return fallback.value_or(std::string());
  }
  echo(key, *v);
  return v->get<std::string>();
}

void ObjectReader::ignore_string(std::string_view key) {
  const Json* v = lookup(key, false);
  if (v != nullptr && !v->is_string()) issues_.add(child(key), abbreviate(*v), "must be a string");
}

Vec3 ObjectReader::vec3(std::string_view key, std::optional<Vec3> fallback) {
  const Json* v = lookup(key, !fallback.has_value());
  const Vec3 zero = Vec3::Zero();
  if (v == nullptr) {
    if (fallback) echo(key, Json::array({(*fallback)[0], (*fallback)[1], (*fallback)[2]}));
    return fallback.value_or(zero);
  }
  if (!v->is_array() || v->size() != 3) {
    issues_.add(child(key), abbreviate(*v), "must be an array of 3 numbers");
    return fallback.value_or(zero);
  }
  Vec3 out = zero;
  bool ok = true;
  for (std::size_t k = 0; k < 3; ++k) {
    const auto d =
        check_number((*v)[k], child(key) + "/" + std::to_string(k), Range::any(), issues_);
    ok = ok && d.has_value();
    if (d) out[static_cast<Eigen::Index>(k)] = *d;
  }
  if (!ok) return fallback.value_or(zero);
  echo(key, Json::array({out[0], out[1], out[2]}));
  return out;
}

ObjectReader ObjectReader::object(std::string_view key, bool required) {
  const Json* v = lookup(key, required);
  if (broken_ || (v == nullptr && required)) {
    return ObjectReader(nullptr, out_, child(key), issues_, true);
  }
  Json& slot = out_[std::string(key)];
  slot = Json::object();
  return ObjectReader(v, slot, child(key), issues_);
}

std::optional<ObjectReader> ObjectReader::optional_object(std::string_view key) {
  const Json* v = lookup(key, false);
  if (v == nullptr) return std::nullopt;
  Json& slot = out_[std::string(key)];
  slot = Json::object();
  return ObjectReader(v, slot, child(key), issues_);
}

ArrayReader ObjectReader::array(std::string_view key, std::size_t min_items) {
  const Json* v = lookup(key, true);
  if (v == nullptr) return ArrayReader(nullptr, out_, child(key), issues_, true);
  if (!v->is_array()) {
    issues_.add(child(key), abbreviate(*v), "must be an array");
    return ArrayReader(nullptr, out_, child(key), issues_, true);
  }
  if (v->size() < min_items) {
    issues_.add(child(key), abbreviate(*v),
                "must have at least " + std::to_string(min_items) + " item(s)");
    return ArrayReader(nullptr, out_, child(key), issues_, true);
  }
  Json& slot = out_[std::string(key)];
  slot = Json::array();
  // Pre-size: the elements are filled through references, which a later push_back would break.
  for (std::size_t i = 0; i < v->size(); ++i) slot.push_back(nullptr);
  return ArrayReader(v, slot, child(key), issues_, false);
}

void ObjectReader::finish() {
  if (broken_ || raw_ == nullptr || !check_unknown_) return;
  for (const auto& [key, value] : raw_->items()) {
    if (known_.contains(key)) continue;
    std::string allowed;
    for (const auto& k : known_) allowed += (allowed.empty() ? "" : ", ") + k;
    issues_.add(child(key), abbreviate(value), "unknown key (allowed here: " + allowed + ")");
  }
}

// ArrayReader -------------------------------------------------------------------------------------

ArrayReader::ArrayReader(const Json* raw, Json& out, std::string pointer, Issues& issues,
                         bool broken)
    : raw_(broken ? nullptr : raw), out_(out), pointer_(std::move(pointer)), issues_(issues) {}

ObjectReader ArrayReader::object(std::size_t i) {
  SPOUTDEM_ASSERT(raw_ != nullptr && i < raw_->size(), "array index out of range");
  return ObjectReader(&(*raw_)[i], out_[i], child(i), issues_);
}

double ArrayReader::number(std::size_t i, const Range& range) {
  SPOUTDEM_ASSERT(raw_ != nullptr && i < raw_->size(), "array index out of range");
  const auto d = check_number((*raw_)[i], child(i), range, issues_);
  if (!d) return 0.0;
  out_[i] = *d;
  return *d;
}

}  // namespace spoutdem::config::detail
