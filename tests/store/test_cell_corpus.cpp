// Replays fuzz/corpus/cell/ (the seeds and the regression inputs fuzz_cell found) through the fuzz harness
// itself (fuzz/fuzz_cell.cpp is compiled into this test): each input, as a blob and wrapped in a valid
// envelope, must decode to a consistent cloud that re-encodes bit-exactly, or throw wiln::Error; the harness
// aborts on anything else. Keeps the corpus meaningful in CI, where the fuzzer itself does not run.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "test_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
namespace wiln::fuzz {
extern int accepted;  // decoded blobs (the harness counts them)
}

using namespace wiln;

TEST(CellCorpus, EveryFuzzInputDecodesOrIsRefusedWithAMessage) {
  const auto dir = test::source_dir() / "fuzz" / "corpus" / "cell";
  ASSERT_TRUE(std::filesystem::is_directory(dir)) << dir;
  int files = 0;
  const int accepted0 = fuzz::accepted;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    SCOPED_TRACE(e.path().string());
    std::ifstream in(e.path(), std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_LE(bytes.size(), 16384u) << "corpus files are meant to stay small";
    EXPECT_EQ(LLVMFuzzerTestOneInput(bytes.data(), bytes.size()), 0);
    ++files;
  }
  EXPECT_GE(files, 5);
  // The blob seeds are valid cells and the payload seeds valid payloads: the round trip ran on them.
  EXPECT_GE(fuzz::accepted - accepted0, 5);
}
