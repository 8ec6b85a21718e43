// Replays fuzz/corpus/cell/ (the seeds and the regression inputs fuzz_cell found) through the fuzz harness
// itself (fuzz/fuzz_cell.cpp is compiled into this test): each input, as a blob and wrapped in a valid
// envelope, must decode to a consistent cloud that re-encodes bit-exactly, or throw wiln::Error; the harness
// aborts on anything else. Keeps the corpus meaningful in CI, where the fuzzer itself does not run.
#include <gtest/gtest.h>

#include "harness.hpp"
#include "test_support.hpp"

using namespace wiln;

TEST(CellCorpus, EveryFuzzInputDecodesOrIsRefusedWithAMessage) {
  const int accepted0 = fuzz::accepted;
  const int files = test::for_each_corpus_file(test::source_dir() / "fuzz" / "corpus" / "cell", [](const auto&, const auto& b) {
    EXPECT_EQ(LLVMFuzzerTestOneInput(b.data(), b.size()), 0);
  });
  EXPECT_GE(files, 6);
  // The blob seeds are valid cells and the payload seeds valid payloads: the round trip ran on them.
  EXPECT_GE(fuzz::accepted - accepted0, 5);
}
