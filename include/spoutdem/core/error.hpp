// Errors that cross module boundaries. InputError is bad user input (manifest, command line,
// checkpoint of another run): the CLI maps it to exit status 2. Other failures are RuntimeError
// (exit 1). Programmer errors are assertions (SPOUTDEM_ASSERT), on in the test build.
#pragma once

#include <stdexcept>
#include <string>

namespace spoutdem {

/// Bad input: names where (a JSON pointer, a file, an option), the offending value and the rule.
class InputError : public std::runtime_error {
 public:
  InputError(std::string where, std::string value, std::string rule)
      : std::runtime_error(where + ": " + (value.empty() ? std::string() : value + ": ") + rule),
        where_(std::move(where)),
        value_(std::move(value)),
        rule_(std::move(rule)) {}
  const std::string& where() const { return where_; }
  const std::string& value() const { return value_; }
  const std::string& rule() const { return rule_; }

 private:
  std::string where_;
  std::string value_;
  std::string rule_;
};

/// An environmental or run-time failure (I/O, full disk, corrupt file) with a clear message.
class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

[[noreturn]] void assertion_failed(const char* expr, const char* file, int line, const char* msg);

}  // namespace spoutdem

// On unless the build sets SPOUTDEM_ASSERTS=OFF: assertions guard invariants off the hot paths.
#ifndef SPOUTDEM_ENABLE_ASSERTS
#define SPOUTDEM_ASSERT(expr, msg) ((void)0)
#else
#define SPOUTDEM_ASSERT(expr, msg) \
  ((expr) ? (void)0 : ::spoutdem::assertion_failed(#expr, __FILE__, __LINE__, msg))
#endif
