#include "test_support.hpp"

#include <chrono>
#include <cstdlib>

namespace wiln::test {

std::filesystem::path source_dir() {
  if (const char* s = std::getenv("WILN_SOURCE_DIR")) return s;
  return WILN_SOURCE_DIR_DEFAULT;
}

std::filesystem::path data_dir() {
  if (const char* d = std::getenv("WILN_DATA_DIR")) return d;
  return source_dir().parent_path() / "shared" / "data";
}

std::uint64_t fresh_seed() {
  if (const char* s = std::getenv("WILN_TEST_SEED")) return std::strtoull(s, nullptr, 10);
  std::random_device rd;
  const std::uint64_t seed = (static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^
                             static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  ::testing::Test::RecordProperty("seed", std::to_string(seed));
  return seed;
}

}  // namespace wiln::test
