// kd-tree matcher: exact kNN against brute force, libnabo's ε and d_max semantics, and the neighbour-reuse
// cache returning exactly what fresh searches return.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "scenes.hpp"
#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/registration/kdtree.hpp"
#include "wiln/registration/matcher.hpp"
#include "wiln/registration/outlier_filter.hpp"

using namespace wiln;
using namespace wiln::registration;

namespace {
std::vector<std::pair<float, std::uint32_t>> brute_knn(const Eigen::Matrix3Xf& P, const Eigen::Vector3f& q, int k,
                                                       float dmax) {
  std::vector<std::pair<float, std::uint32_t>> all;
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    const float d = (P.col(i) - q).squaredNorm();
    if (d < dmax * dmax) all.emplace_back(d, static_cast<std::uint32_t>(i));
  }
  std::sort(all.begin(), all.end());
  if (static_cast<int>(all.size()) > k) all.resize(static_cast<size_t>(k));
  return all;
}
}  // namespace

TEST(KdTree, ExactSearchMatchesBruteForceWithMaxDistance) {
  WILN_SEEDED_RNG();
  const PointCloud ref = test::courtyard(rng, 4000);
  KdTree tree(ref.points());
  std::uniform_real_distribution<float> u(-20, 20);
  std::vector<std::uint32_t> idx(7);
  std::vector<float> d2(7);
  for (int t = 0; t < 300; ++t) {
    const Eigen::Vector3f q(u(rng), u(rng), u(rng) * 0.2f);
    const auto truth = brute_knn(ref.points(), q, 7, 2.0f);
    const int found = tree.knn(q.data(), 7, 2.0f, 0.0f, idx.data(), d2.data());
    ASSERT_EQ(found, static_cast<int>(truth.size()));
    for (int j = 0; j < found; ++j) {
      EXPECT_FLOAT_EQ(d2[static_cast<size_t>(j)], truth[static_cast<size_t>(j)].first);
      EXPECT_LT(d2[static_cast<size_t>(j)], 4.0f);
    }
  }
}

TEST(KdTree, ApproximateSearchIsWithinOnePlusEpsilon) {
  WILN_SEEDED_RNG();
  const PointCloud ref = test::courtyard(rng, 6000);
  KdTree tree(ref.points());
  std::uniform_real_distribution<float> u(-20, 20);
  std::vector<std::uint32_t> idx(5);
  std::vector<float> d2(5);
  const float eps = 1.0f;
  for (int t = 0; t < 300; ++t) {
    const Eigen::Vector3f q(u(rng), u(rng), u(rng) * 0.2f);
    const auto truth = brute_knn(ref.points(), q, 5, 1e9f);
    const int found = tree.knn(q.data(), 5, std::numeric_limits<float>::infinity(), eps, idx.data(), d2.data());
    ASSERT_EQ(found, 5);
    // libnabo's guarantee: the i-th returned neighbour is within (1+ε) of the i-th true one (distances).
    for (int j = 0; j < found; ++j)
      EXPECT_LE(std::sqrt(d2[static_cast<size_t>(j)]),
                (1 + eps) * std::sqrt(truth[static_cast<size_t>(j)].first) * 1.0001f + 1e-6f);
  }
}

TEST(KdTreeMatcher, NeighbourReuseReturnsExactlyWhatFreshSearchesReturn) {
  WILN_SEEDED_RNG();
  const PointCloud ref = test::courtyard(rng, 20000, 0.01f);
  const PointCloud reading0 = test::courtyard(rng, 8000, 0.01f);
  KdTree tree(ref.points());
  for (int knn : {1, 7}) {
    MatcherOptions with;
    with.knn = knn;
    with.epsilon = 0.0;  // exactness is guaranteed for exact search
    with.max_distance = 1.0;
    MatcherOptions without = with;
    without.reuse_neighbours = false;
    KdTreeMatcher cached(with), fresh(without);
    Eigen::Matrix3Xf P = reading0.points();
    std::normal_distribution<float> step(0.0f, 0.01f);
    std::int64_t reused = 0;
    for (int it = 0; it < 12; ++it) {
      // A small rigid motion per "iteration", as ICP makes: shrinking steps.
      const float s = (it < 3 ? 10.0f : 1.0f);
      Eigen::AngleAxisf R(s * step(rng) * 0.1f, Eigen::Vector3f::UnitZ());
      const Eigen::Vector3f t(s * step(rng), s * step(rng), s * step(rng));
      P = (R.toRotationMatrix() * P).colwise() + t;
      Matches a, b;
      cached.match(tree, P, a);
      fresh.match(tree, P, b);
      reused += cached.stats().reused;
      ASSERT_EQ(a.count, b.count) << "knn " << knn << " iteration " << it;
      for (Eigen::Index i = 0; i < P.cols(); ++i)
        for (int j = 0; j < a.count[static_cast<size_t>(i)]; ++j) {
          const size_t sl = static_cast<size_t>(i) * knn + j;
          ASSERT_FLOAT_EQ(a.sq_distance[sl], b.sq_distance[sl]) << "point " << i << " slot " << j;
        }
    }
    // The cache must actually serve most queries once steps are small, or it is pointless.
    EXPECT_GT(reused, 12 * P.cols() / 3) << "knn " << knn;
  }
}

TEST(KdTreeMatcher, RejectsBadOptions) {
  MatcherOptions o;
  o.knn = 0;
  EXPECT_THROW(KdTreeMatcher{o}, Error);
  o.knn = 7;
  o.max_distance = 0;
  EXPECT_THROW(KdTreeMatcher{o}, Error);
}

// The surface-normal outlier filter judges only pairs whose two normals are real: a degenerate one (normal_valid
// 0, its "normal" only the direction to the sensor) keeps the pair, whichever side it is on.
TEST(SurfaceNormalOutlierFilter, JudgesOnlyPairsOfValidNormals) {
  using namespace wiln::registration;
  Matches m;
  m.knn = 1;
  m.count = {1, 1, 1, 1};
  m.reference = {0, 1, 2, 3};
  m.sq_distance = {0.01f, 0.01f, 0.01f, 0.01f};
  Eigen::Matrix3Xf rn(3, 4);
  Eigen::MatrixXf qn(3, 4);
  // Pair 0 agrees; pairs 1–3 are 90° apart (a floor against a wall).
  rn << 0, 0, 0, 0,  //
      0, 0, 0, 0,    //
      1, 1, 1, 1;
  qn << 0, 1, 1, 1,  //
      0, 0, 0, 0,    //
      1, 0, 0, 0;
  Eigen::MatrixXf rvalid(1, 4), qvalid(1, 4);
  rvalid << 1, 1, 0, 1;  // pair 2: the reading's normal degenerate
  qvalid << 1, 1, 1, 0;  // pair 3: the reference's
  const SurfaceNormalOutlierFilter f(0.5, 10);
  std::vector<float> w(4, 1.0f);
  f.apply(m, rn, &rvalid, qn, &qvalid, w);
  EXPECT_EQ(w, (std::vector<float>{1, 0, 1, 1}));
  std::vector<float> all(4, 1.0f);
  f.apply(m, rn, nullptr, qn, nullptr, all);  // no validity: every normal compared
  EXPECT_EQ(all, (std::vector<float>{1, 0, 0, 0}));
}
