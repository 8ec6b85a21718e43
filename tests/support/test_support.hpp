#pragma once
// Shared helpers for wiln's tests: where the real data lives, and seeded random inputs whose seed is
// printed when a test fails (re-run with WILN_TEST_SEED=<seed> to reproduce).
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "wiln/core/transform.hpp"

namespace wiln::test {

// ../shared/data beside the project root (WILN_DATA_DIR overrides). Empty path when absent.
std::filesystem::path data_dir();
// The project root (for config/wiln.yaml).
std::filesystem::path source_dir();

// norlab_icp_mapper/trajectory.csv (ROS Odometry columns: sec, nanosec, frame, child, x, y, z, qx, qy, qz, qw,
// …; map ← base_link): one pose per row, with its stamp as written (for matching cloud_<sec>_<nsec> names).
struct StampedOdometryPose {
  std::string sec, nanosec;
  Isometry3 pose = Isometry3::Identity();
  double t() const { return std::stod(sec) + 1e-9 * std::stod(nanosec); }
};
std::vector<StampedOdometryPose> read_odometry_csv(const std::filesystem::path& csv);

// Calls `replay(path, bytes)` on every regular file of `dir` (a fuzz corpus: seeds and fuzzer-found regressions),
// each under a SCOPED_TRACE of its path, and returns how many there were. Fails the test when `dir` is missing
// or a file exceeds 16 KiB (corpus files are meant to stay small).
int for_each_corpus_file(const std::filesystem::path& dir,
                         const std::function<void(const std::filesystem::path& file,
                                                  const std::vector<std::uint8_t>& bytes)>& replay);

// A fresh seed each run (or WILN_TEST_SEED); recorded as a test property and printed on failure.
std::uint64_t fresh_seed();

}  // namespace wiln::test

// Skips the test when the real data is missing, except under CI (CI=true), where it fails.
#define WILN_REQUIRE_DATA(rel)                                                                       \
  const std::filesystem::path data_path_ = ::wiln::test::data_dir() / (rel);                        \
  do {                                                                                               \
    if (!std::filesystem::exists(data_path_)) {                                                      \
      const char* ci_ = std::getenv("CI");                                                           \
      if (ci_ && std::string(ci_) == "true") FAIL() << "test data missing under CI: " << data_path_; \
      GTEST_SKIP() << "test data not found: " << data_path_ << " (set WILN_DATA_DIR)";               \
    }                                                                                                \
  } while (0)

// Declares `std::mt19937_64 rng` seeded freshly, with the seed in the failure message of every assertion.
#define WILN_SEEDED_RNG()                                       \
  const std::uint64_t seed_ = ::wiln::test::fresh_seed();       \
  SCOPED_TRACE("random seed " + std::to_string(seed_) +         \
               " (reproduce with WILN_TEST_SEED=" + std::to_string(seed_) + ")"); \
  std::mt19937_64 rng(seed_)
