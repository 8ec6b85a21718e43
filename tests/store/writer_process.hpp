#pragma once
// Starts tests/store/store_writer.cpp as a child process (fork + exec, so the child does not inherit this
// process's threads) and collects the steps it reports as committed.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace wiln::store::fixtures {

class WriterProcess {
 public:
  WriterProcess(const std::string& db, const std::string& map, std::uint64_t seed, std::int64_t first_step,
                std::int64_t max_steps, int min_points, int max_points, bool synchronous_full,
                int compression_level = 6) {
    int fds[2];
    if (::pipe(fds) != 0) throw std::runtime_error("pipe failed");
    ::fcntl(fds[0], F_SETFD, FD_CLOEXEC);
    // Everything the child needs is prepared before fork: between fork and exec only exec and _exit run.
    args_ = {WILN_STORE_WRITER, db, map, std::to_string(seed), std::to_string(first_step), std::to_string(fds[1]),
             std::to_string(max_steps), std::to_string(min_points), std::to_string(max_points),
             synchronous_full ? "full" : "normal", std::to_string(compression_level)};
    std::vector<char*> argv;
    for (auto& a : args_) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    fd_ = fds[0];
  }
  ~WriterProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (fd_ >= 0) ::close(fd_);
  }
  WriterProcess(const WriterProcess&) = delete;
  WriterProcess& operator=(const WriterProcess&) = delete;

  // SIGKILL now; returns the wait status.
  int kill_now() {
    ::kill(pid_, SIGKILL);
    return wait();
  }
  int wait() {
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
    return status;
  }
  // The next value reported; nullopt when the writer has exited (blocks until then).
  std::optional<std::int64_t> next() {
    std::int64_t s = 0;
    std::size_t have = 0;
    char* p = reinterpret_cast<char*>(&s);
    while (have < sizeof s) {
      const ssize_t n = ::read(fd_, p + have, sizeof s - have);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return std::nullopt;
      have += static_cast<std::size_t>(n);
    }
    return s;
  }
  // Every value reported (store_writer.cpp: −(s+1) when step s starts, s when it committed); blocks until
  // the writer has exited.
  std::vector<std::int64_t> reported() {
    std::vector<std::int64_t> steps;
    std::int64_t s = 0;
    std::size_t have = 0;
    char* p = reinterpret_cast<char*>(&s);
    for (;;) {
      const ssize_t n = ::read(fd_, p + have, sizeof s - have);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      have += static_cast<std::size_t>(n);
      if (have == sizeof s) {
        steps.push_back(s);
        have = 0;
      }
    }
    return steps;
  }

 private:
  std::vector<std::string> args_;
  pid_t pid_ = -1;
  int fd_ = -1;
};

}  // namespace wiln::store::fixtures
