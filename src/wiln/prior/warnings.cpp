#include "wiln/prior/warnings.hpp"

#include <iostream>

namespace wiln::prior {

Warnings::Warnings() : sink_([](const std::string& m) { std::cerr << "wiln: warning: " << m << "\n"; }) {}

void Warnings::warn(const std::string& kind, const std::string& message) {
  if (counts_[kind]++ == 0 && sink_) print(kind, message);
}

void Warnings::print(const std::string& kind, const std::string& message) const {
  sink_(message + " (further '" + kind + "' warnings are counted, not printed)");
}

std::int64_t Warnings::count(const std::string& kind) const {
  const auto it = counts_.find(kind);
  return it == counts_.end() ? 0 : it->second;
}

std::int64_t Warnings::total() const {
  std::int64_t n = 0;
  for (const auto& [k, c] : counts_) n += c;
  return n;
}

std::string Warnings::summary() const {
  std::string s;
  for (const auto& [k, c] : counts_) s += (s.empty() ? "" : ", ") + k + " x" + std::to_string(c);
  return s;
}

}  // namespace wiln::prior
