#include "interrupt.hpp"

#include <atomic>
#include <csignal>

#include "wiln/core/error.hpp"

namespace wiln::cli {

namespace {
// Lock-free, so that the handler (on whichever thread the signal lands) and the runs' threads may share it.
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void on_signal(int sig) {
  g_signal.store(sig, std::memory_order_relaxed);
  std::signal(sig, SIG_DFL);  // a second one ends the process
}

void install(int sig) {
  // A signal the process inherited as ignored (nohup, a background job) stays ignored.
  if (std::signal(sig, on_signal) == SIG_IGN) std::signal(sig, SIG_IGN);
}
}  // namespace

void install_interrupt_handler() {
  static std::atomic<bool> installed{false};
  if (installed.exchange(true)) return;
  install(SIGINT);
  install(SIGTERM);
}

bool interrupted() { return g_signal.load(std::memory_order_relaxed) != 0; }

void throw_if_interrupted(const std::string& what) {
  const int sig = g_signal.load(std::memory_order_relaxed);
  if (!sig) return;
  throw Error(what + " interrupted by " + (sig == SIGINT ? std::string("SIGINT (Ctrl-C)") : std::string("SIGTERM")) +
              "; what was committed before is kept");
}

}  // namespace wiln::cli
