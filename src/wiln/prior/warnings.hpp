#pragma once
// Counted warnings. A 100 Hz stream with a recurring defect would otherwise print a hundred lines a second:
// each kind of warning is printed the first time (and its count kept), so a summary can report how often it
// happened without flooding the log.
#include <concepts>
#include <cstdint>
#include <functional>
#include <map>
#include <string>

namespace wiln::prior {

class Warnings {
 public:
  using Sink = std::function<void(const std::string& message)>;
  // Default sink: "wiln: warning: MESSAGE" on stderr.
  Warnings();
  explicit Warnings(Sink sink) : sink_(std::move(sink)) {}

  // Counts one occurrence of `kind`; the message goes to the sink only for the first occurrence.
  void warn(const std::string& kind, const std::string& message);
  // The same, with the message made only when it is printed: for a warning that may recur on every step of a
  // 100 Hz stream, whose message would otherwise be formatted each time.
  template <std::invocable F>
  void warn(const std::string& kind, F&& make_message) {
    if (counts_[kind]++ == 0 && sink_) print(kind, make_message());
  }
  std::int64_t count(const std::string& kind) const;
  std::int64_t total() const;
  const std::map<std::string, std::int64_t>& counts() const { return counts_; }
  // "kind ×N, kind ×M" (empty when nothing was warned).
  std::string summary() const;

 private:
  void print(const std::string& kind, const std::string& message) const;
  Sink sink_;
  std::map<std::string, std::int64_t> counts_;
};

}  // namespace wiln::prior
