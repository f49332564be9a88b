#include "spoutdem/worker/signals.hpp"

#include <csignal>

namespace spoutdem::worker {
namespace {
volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_stop_signal(int /*sig*/) {
  g_stop = 1;
}
}  // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
}

bool stop_requested() {
  return g_stop != 0;
}
void request_stop() {
  g_stop = 1;
}
void clear_stop() {
  g_stop = 0;
}

}  // namespace spoutdem::worker
