#pragma once
// Runs the `wiln` program for the end-to-end CLI tests: its exit status and stdout + stderr together.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace wiln::test {

struct CliOutput {
  int status = -1;   // exit status; -1 when it did not exit normally (or could not start)
  std::string text;  // stdout and stderr, interleaved
};

inline CliOutput run_cli(const std::string& binary, const std::string& args) {
  CliOutput r;
  FILE* p = popen((binary + " " + args + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), p)) r.text += buf.data();
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

inline bool has(const CliOutput& o, const std::string& s) { return o.text.find(s) != std::string::npos; }

}  // namespace wiln::test
