#include "progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace wiln::cli {

ProgressBar::ProgressBar(bool quiet)
    : quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0), start_(std::chrono::steady_clock::now()), last_(start_) {}

void ProgressBar::update(double fraction, const std::string& status) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  if (since < (tty_ ? 0.2 : 30.0) && drawn_) return;
  last_ = now;
  drawn_ = true;
  fraction = std::clamp(fraction, 0.0, 1.0);
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const int width = 30, full = static_cast<int>(std::lround(fraction * width));
  std::string bar(static_cast<std::size_t>(full), '#');
  bar.resize(width, '-');
  char eta[32] = "";
  if (fraction > 0.02) {
    const double left = elapsed * (1 - fraction) / fraction;
    std::snprintf(eta, sizeof eta, ", ~%dm%02ds left", static_cast<int>(left) / 60, static_cast<int>(left) % 60);
  }
  std::fprintf(stderr, "%s[%s] %3.0f%% %dm%02ds%s  %s%s", tty_ ? "\r" : "", bar.c_str(), 100 * fraction,
               static_cast<int>(elapsed) / 60, static_cast<int>(elapsed) % 60, eta, status.substr(0, 60).c_str(),
               tty_ ? "\033[K" : "\n");
  std::fflush(stderr);
}

void ProgressBar::done() {
  if (!quiet_ && tty_ && drawn_) std::fputc('\n', stderr);
}

}  // namespace wiln::cli
