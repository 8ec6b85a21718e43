// Replays fuzz/corpus/bag/ (the seeds and the reproducers fuzz_bag found) through the fuzz harness itself
// (fuzz/fuzz_bag.cpp is compiled into this test): each input must be read whole or refused with wiln::Error;
// the harness aborts on anything else. Keeps the corpus meaningful in CI, where the fuzzer itself does not run.
#include <gtest/gtest.h>

#include "harness.hpp"
#include "test_support.hpp"

using namespace wiln;

TEST(BagCorpus, EveryFuzzInputIsReadOrRefusedWithAMessage) {
  const int accepted0 = fuzz::accepted;
  const int files =
      test::for_each_corpus_file(test::source_dir() / "fuzz" / "corpus" / "bag", [](const auto&, const auto& b) {
        EXPECT_EQ(LLVMFuzzerTestOneInput(b.data(), b.size()), 0);
      });
  EXPECT_GE(files, 4);
  EXPECT_GE(fuzz::accepted - accepted0, 4);  // the seeds: valid bags of each message type and chunk compression
}
