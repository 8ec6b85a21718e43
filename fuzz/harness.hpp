#pragma once
// What every libFuzzer harness here shares: the entry point (also called by the corpus-replay tests, which
// compile a harness in), how a broken invariant is reported, and a count of the inputs that were accepted
// (so that a replay test can tell that its valid seeds really went the whole way).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace wiln::fuzz {

inline int accepted = 0;

[[noreturn]] inline void bug(const char* what) {
  std::fprintf(stderr, "invariant broken: %s\n", what);
  std::abort();
}

}  // namespace wiln::fuzz
