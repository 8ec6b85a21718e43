// Replays fuzz/corpus/cloud_message/ (the seeds and the regression inputs fuzz_cloud_message found) through the
// fuzz harness itself (fuzz/fuzz_cloud_message.cpp is compiled into this test): each input must convert to a
// consistent cloud or throw wiln::Error; the harness aborts on anything else. Keeps the corpus meaningful in
// CI, where the fuzzer itself does not run.
#include <gtest/gtest.h>

#include "harness.hpp"
#include "test_support.hpp"

using namespace wiln;

TEST(CloudCorpus, EveryFuzzInputConvertsOrIsRefusedWithAMessage) {
  const int accepted0 = fuzz::accepted;
  const int files =
      test::for_each_corpus_file(test::source_dir() / "fuzz" / "corpus" / "cloud_message", [](const auto&, const auto& b) {
        EXPECT_EQ(LLVMFuzzerTestOneInput(b.data(), b.size()), 0);
      });
  EXPECT_GE(files, 5);
  EXPECT_GE(fuzz::accepted - accepted0, 4);  // the seeds are valid Ouster, Velodyne, Hesai, big-endian layouts
}
