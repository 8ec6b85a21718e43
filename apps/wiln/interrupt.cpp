#include "interrupt.hpp"

#include <atomic>
#include <csignal>

#include "wiln/core/error.hpp"

namespace wiln::cli {

namespace {
volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_signal(int sig) {
  g_signal = sig;
  std::signal(sig, SIG_DFL);  // a second one ends the process
}
}  // namespace

void install_interrupt_handler() {
  static std::atomic<bool> installed{false};
  if (installed.exchange(true)) return;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

bool interrupted() { return g_signal != 0; }

void throw_if_interrupted(const std::string& what) {
  if (!g_signal) return;
  throw Error(what + " interrupted by " + (g_signal == SIGINT ? std::string("SIGINT (Ctrl-C)") : std::string("SIGTERM")) +
              "; what was committed before is kept");
}

}  // namespace wiln::cli
