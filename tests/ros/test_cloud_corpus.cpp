// Replays fuzz/corpus/cloud_message/ (the seeds and the regression inputs fuzz_cloud_message found) through the
// fuzz harness itself (fuzz/fuzz_cloud_message.cpp is compiled into this test): each input must convert to a
// consistent cloud or throw wiln::Error; the harness aborts on anything else. Keeps the corpus meaningful in
// CI, where the fuzzer itself does not run.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "test_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
namespace wiln::fuzz {
extern int accepted;  // converted messages (the harness counts them)
}

TEST(CloudCorpus, EveryFuzzInputConvertsOrIsRefusedWithAMessage) {
  const auto dir = wiln::test::source_dir() / "fuzz" / "corpus" / "cloud_message";
  ASSERT_TRUE(std::filesystem::is_directory(dir)) << dir;
  int files = 0;
  const int accepted0 = wiln::fuzz::accepted;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    SCOPED_TRACE(e.path().string());
    std::ifstream in(e.path(), std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_LE(bytes.size(), 16384u) << "corpus files are meant to stay small";
    EXPECT_EQ(LLVMFuzzerTestOneInput(bytes.data(), bytes.size()), 0);
    ++files;
  }
  EXPECT_GE(files, 4);
  EXPECT_GE(wiln::fuzz::accepted - accepted0, 4);  // the seeds are valid Ouster, Velodyne, Hesai, big-endian layouts
}
