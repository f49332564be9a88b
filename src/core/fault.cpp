#include "spoutdem/core/fault.hpp"

#include <csignal>
#include <cstdlib>
#include <string>
#include <string_view>

#include "spoutdem/core/logging.hpp"

namespace spoutdem {
namespace {

struct FaultSpec {
  std::string point;  ///< empty: no fault asked for
  long hit = 0;       ///< kill on this hit (from 1)
  long seen = 0;
};

FaultSpec& spec() {
  static FaultSpec s = [] {
    FaultSpec f;
    const char* env = std::getenv("SPOUTDEM_DEBUG_CRASH_AT");
    if (env == nullptr) return f;
    const std::string_view v(env);
    const auto colon = v.rfind(':');
    if (colon != std::string_view::npos) {
      f.point = std::string(v.substr(0, colon));
      f.hit = std::strtol(std::string(v.substr(colon + 1)).c_str(), nullptr, 10);
    }
    if (f.hit < 1 || (f.point != "checkpoint_write" && f.point != "catalog_commit")) {
      log().warn(
          "SPOUTDEM_DEBUG_CRASH_AT={}: ignored; expected <point>:<n>, point checkpoint_write "
          "or catalog_commit, n >= 1",
          v);
      f.point.clear();
      return f;
    }
    log().warn("SPOUTDEM_DEBUG_CRASH_AT: this process kills itself at hit {} of {} (a test aid)",
               f.hit, f.point);
    return f;
  }();
  return s;
}

}  // namespace

void fault_point(const char* point) {
  FaultSpec& f = spec();
  if (f.point.empty() || f.point != point) return;
  if (++f.seen == f.hit) std::raise(SIGKILL);
}

}  // namespace spoutdem
