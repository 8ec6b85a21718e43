#pragma once
// A one-line progress bar on stderr: redrawn in place on a terminal, a plain line every 30 s otherwise (CI logs).
#include <chrono>
#include <string>

namespace wiln::cli {

class ProgressBar {
 public:
  explicit ProgressBar(bool quiet = false);
  void update(double fraction, const std::string& status);
  void done();

 private:
  bool quiet_, tty_;
  std::chrono::steady_clock::time_point start_, last_;
  bool drawn_ = false;
};

}  // namespace wiln::cli
