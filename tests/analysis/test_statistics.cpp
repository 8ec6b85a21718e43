// core/statistics: NaN-aware order statistics (used for the report's medians, maxima and percentiles).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/core/statistics.hpp"

using namespace wiln;

namespace {
const double kNan = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();
}  // namespace

TEST(Statistics, KnownValues) {
  const std::vector<double> v{3, 1, 4, 1, 5, 9, 2, 6};
  EXPECT_DOUBLE_EQ(stats::median(v), 3.5);
  EXPECT_DOUBLE_EQ(stats::mean(v), 31.0 / 8);
  EXPECT_DOUBLE_EQ(stats::min(v), 1);
  EXPECT_DOUBLE_EQ(stats::max(v), 9);
  EXPECT_EQ(stats::count(v), 8u);
  // NumPy's default (linear) percentiles: np.percentile([1, 2, 3, 4], [0, 25, 95, 100]).
  const std::vector<double> w{4, 1, 3, 2};
  EXPECT_DOUBLE_EQ(stats::percentile(w, 0), 1.0);
  EXPECT_DOUBLE_EQ(stats::percentile(w, 25), 1.75);
  EXPECT_DOUBLE_EQ(stats::percentile(w, 95), 3.85);
  EXPECT_DOUBLE_EQ(stats::percentile(w, 100), 4.0);
  EXPECT_DOUBLE_EQ(stats::median(std::vector<double>{7}), 7);
  EXPECT_DOUBLE_EQ(stats::percentile(std::vector<double>{7}, 99), 7);
}

TEST(Statistics, NaNIsSkippedInfIsAValue) {
  const std::vector<double> v{kNan, 2, kNan, 1, 3, kNan};
  EXPECT_EQ(stats::count(v), 3u);
  EXPECT_DOUBLE_EQ(stats::median(v), 2);
  EXPECT_DOUBLE_EQ(stats::mean(v), 2);
  EXPECT_DOUBLE_EQ(stats::max(v), 3);
  EXPECT_DOUBLE_EQ(stats::min(v), 1);
  const std::vector<double> w{1, kInf, 2};
  EXPECT_EQ(stats::max(w), kInf);
  EXPECT_DOUBLE_EQ(stats::median(w), 2);
  EXPECT_EQ(stats::percentile(std::vector<double>{kInf, kInf}, 50), kInf);  // not inf − inf = NaN
}

TEST(Statistics, EmptyGivesNaNOrANamedError) {
  const std::vector<double> empty, all_nan{kNan, kNan};
  for (const auto* v : {&empty, &all_nan}) {
    EXPECT_TRUE(std::isnan(stats::median(*v)));
    EXPECT_TRUE(std::isnan(stats::mean(*v)));
    EXPECT_TRUE(std::isnan(stats::max(*v)));
    EXPECT_TRUE(std::isnan(stats::percentile(*v, 95)));
    try {
      stats::median(*v, stats::OnEmpty::Throw, "cross-track error");
      FAIL();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("median of cross-track error"), std::string::npos) << e.what();
    }
    EXPECT_THROW(stats::max(*v, stats::OnEmpty::Throw), Error);
    EXPECT_THROW(stats::mean(*v, stats::OnEmpty::Throw), Error);
    EXPECT_THROW(stats::percentile(*v, 5, stats::OnEmpty::Throw), Error);
  }
  EXPECT_THROW(stats::percentile(std::vector<double>{1}, 101), Error);
  EXPECT_THROW(stats::percentile(std::vector<double>{1}, kNan), Error);
}

TEST(Statistics, PercentilesMatchASortedReference) {
  WILN_SEEDED_RNG();
  std::uniform_int_distribution<int> size(1, 300);
  std::normal_distribution<double> x(0, 10);
  std::uniform_real_distribution<double> p(0, 100);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> v(static_cast<std::size_t>(size(rng)));
    for (double& e : v) e = x(rng);
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    const double q = p(rng);
    const double h = q / 100 * (s.size() - 1);
    const std::size_t lo = static_cast<std::size_t>(std::floor(h));
    const double ref = lo + 1 < s.size() ? s[lo] + (h - lo) * (s[lo + 1] - s[lo]) : s[lo];
    EXPECT_NEAR(stats::percentile(v, q), ref, 1e-12);
    EXPECT_DOUBLE_EQ(stats::percentile(v, 50), stats::median(v));
  }
}
