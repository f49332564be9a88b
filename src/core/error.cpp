#include "spoutdem/core/error.hpp"

#include <cstdio>
#include <cstdlib>

namespace spoutdem {

void assertion_failed(const char* expr, const char* file, int line, const char* msg) {
  std::fprintf(stderr, "spoutdem: assertion failed: %s (%s) at %s:%d\n", expr, msg, file, line);
  std::abort();
}

}  // namespace spoutdem
