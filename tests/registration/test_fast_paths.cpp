// The fast paths of the registration chain (issue 6) against plain reference implementations, on fresh
// random inputs: each must give what the straightforward computation gives (exactly, or within rounding),
// and ICP with every fast path on must land where ICP with them off lands.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "scenes.hpp"
#include "test_support.hpp"
#include "wiln/core/config.hpp"
#include "wiln/core/error.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/registration/error_minimizer.hpp"
#include "wiln/registration/icp.hpp"
#include "wiln/registration/kdtree.hpp"
#include "wiln/registration/matcher.hpp"
#include "wiln/registration/outlier_filter.hpp"
#include "wiln/registration/reading_filters.hpp"
#include "wiln/registration/reference.hpp"

using namespace wiln;
using namespace wiln::registration;

namespace {

// The guarantee of a kNN answer with libnabo's ε bounded by d_max (matcher.hpp): sorted, true distances,
// closer than d_max, and every point not returned at least W/(1+ε) away, W = k-th distance if k were found,
// else d_max. Checked by brute force.
void expect_valid_answer(const Eigen::Matrix3Xf& P, const Eigen::Vector3f& q, const std::uint32_t* idx,
                         const float* d2, int found, int k, float eps, float dmax, const std::string& where) {
  ASSERT_LE(found, k) << where;
  std::vector<std::uint8_t> returned(static_cast<size_t>(P.cols()), 0);
  for (int j = 0; j < found; ++j) {
    ASSERT_LT(idx[j], static_cast<std::uint32_t>(P.cols())) << where;
    ASSERT_FALSE(returned[idx[j]]) << where << ": duplicate neighbour";
    returned[idx[j]] = 1;
    const float true_d2 = (P.col(idx[j]) - q).squaredNorm();
    ASSERT_NEAR(d2[j], true_d2, 1e-5f * (1 + true_d2)) << where;
    ASSERT_LT(d2[j], dmax * dmax) << where;
    if (j > 0) {
      ASSERT_LE(d2[j - 1], d2[j]) << where;
    }
  }
  const float w = found == k ? std::sqrt(d2[k - 1]) : dmax;
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    if (returned[static_cast<size_t>(i)]) continue;
    ASSERT_GE(std::sqrt((P.col(i) - q).squaredNorm()) * (1 + eps) * (1 + 1e-4f), w)
        << where << ": point " << i << " not returned but closer than W/(1+ε)";
  }
}

}  // namespace

// Neighbour reuse with the Table 1 matcher (ε = 1): every answer from the cache must be an answer a fresh
// search is allowed to give, over ICP-like motions (large steps first, then millimetres).
TEST(FastPaths, NeighbourReuseKeepsTheEpsilonGuaranteeOfAFreshSearch) {
  WILN_SEEDED_RNG();
  const PointCloud ref = test::courtyard(rng, 6000, 0.01f);
  const PointCloud reading0 = test::courtyard(rng, 600, 0.01f);
  KdTree tree(ref.points());
  for (int extra : {0, 3}) {
    MatcherOptions o;  // Table 1: knn 7, ε 1, d_max 2 m
    o.reuse_extra = extra;
    KdTreeMatcher matcher(o);
    Eigen::Matrix3Xf P = reading0.points();
    std::normal_distribution<float> step(0.0f, 0.01f);
    std::int64_t reused = 0;
    for (int it = 0; it < 10; ++it) {
      const float s = it < 2 ? 5.0f : 0.5f;
      Eigen::AngleAxisf R(s * step(rng) * 0.2f, Eigen::Vector3f::UnitZ());
      const Eigen::Vector3f t(s * step(rng), s * step(rng), s * step(rng));
      P = (R.toRotationMatrix() * P).colwise() + t;
      Matches m;
      matcher.match(tree, P, m);
      reused += matcher.stats().reused;
      for (Eigen::Index i = 0; i < P.cols(); ++i) {
        const size_t base = static_cast<size_t>(i) * 7;
        expect_valid_answer(ref.points(), P.col(i), m.reference.data() + base, m.sq_distance.data() + base,
                            m.count[static_cast<size_t>(i)], 7, 1.0f, 2.0f,
                            "extra " + std::to_string(extra) + " iteration " + std::to_string(it) + " point " +
                                std::to_string(i));
      }
    }
    EXPECT_GT(reused, 10 * P.cols() / 3) << "the cache must serve most queries once the steps are small";
  }
}

TEST(FastPaths, KdTreeSearchItselfKeepsTheEpsilonGuarantee) {
  WILN_SEEDED_RNG();
  const PointCloud ref = test::courtyard(rng, 5000, 0.01f);
  KdTree tree(ref.points());
  std::uniform_real_distribution<float> u(-20, 20);
  std::uint32_t idx[7];
  float d2[7];
  for (int t = 0; t < 200; ++t) {
    const Eigen::Vector3f q(u(rng), u(rng), u(rng) * 0.2f);
    const int found = tree.knn(q.data(), 7, 2.0f, 1.0f, idx, d2);
    expect_valid_answer(ref.points(), q, idx, d2, found, 7, 1.0f, 2.0f, "query " + std::to_string(t));
  }
}

// The radix select must return exactly nth_element's element, ties and all.
TEST(FastPaths, TrimmedFilterQuantileIsNthElementsElement) {
  WILN_SEEDED_RNG();
  std::uniform_int_distribution<int> count(0, 7), pick(0, 3);
  std::uniform_real_distribution<float> d(0.0f, 4.0f);
  for (int trial = 0; trial < 20; ++trial) {
    Matches m;
    m.knn = 7;
    const int n = 2000 + trial * 500;
    m.count.resize(static_cast<size_t>(n));
    m.sq_distance.assign(static_cast<size_t>(n) * 7, -1.0f);  // empty slots hold garbage: must be ignored
    m.reference.assign(static_cast<size_t>(n) * 7, 0);
    std::vector<float> all;
    for (int i = 0; i < n; ++i) {
      const int c = count(rng);
      m.count[static_cast<size_t>(i)] = static_cast<std::uint8_t>(c);
      for (int j = 0; j < c; ++j) {
        // Many exact ties (quantized values) and a spread of magnitudes (squared distances of 1 mm … 2 m).
        float v = pick(rng) == 0 ? std::round(d(rng) * 8) / 8 : d(rng) * d(rng) * d(rng) / 16;
        if (pick(rng) == 0) v = 0.0f;
        m.sq_distance[static_cast<size_t>(i) * 7 + j] = v;
        all.push_back(v);
      }
    }
    for (double ratio : {0.05, 0.5, 0.7, 0.999, 1.0}) {
      TrimmedDistanceOutlierFilter f(ratio);
      std::vector<float> w;
      const std::size_t kept = f.compute(m, w);
      float limit;
      if (ratio >= 1.0) {
        limit = *std::max_element(all.begin(), all.end());
      } else {
        std::vector<float> s = all;
        const auto nth = s.begin() + static_cast<std::ptrdiff_t>(static_cast<double>(s.size()) * ratio);
        std::nth_element(s.begin(), nth, s.end());
        limit = *nth;
      }
      std::size_t expect = 0;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < 7; ++j) {
          const size_t sl = static_cast<size_t>(i) * 7 + j;
          const bool valid = j < m.count[static_cast<size_t>(i)];
          const float want = valid && m.sq_distance[sl] <= limit ? 1.0f : 0.0f;
          expect += want > 0;
          ASSERT_EQ(w[sl], want) << "ratio " << ratio << " slot " << sl;
        }
      EXPECT_EQ(kept, expect);
    }
  }
}

// Normal equations of the minimizer against a plain accumulation written out here.
TEST(FastPaths, PointToPlaneNormalEquationsMatchAPlainSum) {
  WILN_SEEDED_RNG();
  const PointCloud refc = test::courtyard(rng, 3000, 0.005f);
  Reference ref(refc, ReferenceOptions{}, true);
  const PointCloud reading = test::courtyard(rng, 1500, 0.005f);
  Eigen::Matrix3Xf P = (reading.points().colwise() - ref.mean().cast<float>()).eval();
  KdTreeMatcher matcher(MatcherOptions{});
  Matches m;
  matcher.match(ref.tree(), P, m);
  std::vector<float> w;
  TrimmedDistanceOutlierFilter(0.7).compute(m, w);
  const auto& N = ref.cloud().descriptor(descriptor::kNormals);
  const auto& V = ref.cloud().descriptor(descriptor::kNormalValid);
  for (bool four : {true, false}) {
    ErrorMinimizerOptions o;
    o.force_4dof = four;
    const MinimizerOutput out = ErrorMinimizer(o).minimize(
        MinimizerInput{&P, &ref.centered_points(), &N, &V, &m, &w}, true);
    ASSERT_TRUE(out.ok) << out.failure;
    const int D = four ? 4 : 6;
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(D, D);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(D);
    double sq = 0, ab = 0, ws = 0;
    std::size_t pairs = 0;
    for (Eigen::Index i = 0; i < P.cols(); ++i)
      for (int j = 0; j < m.count[static_cast<size_t>(i)]; ++j) {
        const size_t s = static_cast<size_t>(i) * 7 + j;
        if (w[s] <= 0 || V(0, m.reference[s]) <= 0) continue;
        const Eigen::Vector3d p = P.col(i).cast<double>(), q = ref.centered_points().col(m.reference[s]).cast<double>();
        const Eigen::Vector3d n = N.col(m.reference[s]).cast<double>();
        const double r = (p - q).dot(n);
        Eigen::VectorXd F(D);
        if (four) {
          F << Eigen::Vector3d::UnitZ().cross(p).dot(n), n;
        } else {
          F << p.cross(n), n;
        }
        A += F * F.transpose();
        b -= r * F;
        sq += r * r;
        ab += std::abs(r);
        ws += 1;
        ++pairs;
      }
    EXPECT_EQ(out.pairs, pairs);
    EXPECT_NEAR(out.weight_sum, ws, 1e-9);
    EXPECT_NEAR(out.weighted_squared_error, sq, 1e-9 * (1 + sq));
    EXPECT_NEAR(out.weighted_abs_error, ab, 1e-9 * (1 + ab));
    EXPECT_LT((out.normal_matrix - A).norm(), 1e-9 * A.norm());
    // The update solves A x = b.
    Eigen::VectorXd x = A.ldlt().solve(b);
    Eigen::VectorXd got(D);
    if (four) {
      got << yaw_of(out.delta.linear()), out.delta.translation();
    } else {
      const Eigen::AngleAxisd aa(out.delta.linear());
      got << aa.angle() * aa.axis(), out.delta.translation();
    }
    EXPECT_LT((got - x).norm(), 1e-9 + 1e-7 * x.norm()) << (four ? "4-DOF" : "6-DOF");
  }
}

// The mask form of the chain keeps exactly the points (and order) the copying form keeps, with a filter
// without a mask form (voxel grid) in the middle and NaN points in the input.
TEST(FastPaths, FilteredPointsEqualDropInvalidThenApplyFilters) {
  WILN_SEEDED_RNG();
  std::uniform_real_distribution<float> u(-30, 30);
  for (int trial = 0; trial < 4; ++trial) {
    PointCloud c(20000);
    for (Eigen::Index i = 0; i < c.size(); ++i) c.point(i) = Eigen::Vector3f(u(rng), u(rng), u(rng) / 10);
    for (int j = 0; j < 50; ++j) c.point(j * 97) = Eigen::Vector3f(NAN, 0, 1);
    c.add_descriptor(descriptor::kIntensity, 1, 7.0f);
    ReadingFilterChain chain = table1_reading_filters();
    if (trial % 2) {
      chain.insert(chain.begin() + 2, std::make_shared<VoxelGridFilter>(0.5));
      chain.push_back(std::make_shared<RandomSamplingFilter>(0.5, 3));
    }
    PointCloud slow = c;
    slow.drop_invalid(false);
    apply_filters(chain, slow);
    const PointCloud fast = filtered_points(chain, c);
    ASSERT_EQ(fast.size(), slow.size()) << "trial " << trial;
    EXPECT_TRUE(fast.points() == slow.points()) << "trial " << trial;
    EXPECT_GT(fast.size(), 1000);
  }
}

TEST(FastPaths, GivenNormalsKeepTheirDegenerateFlag) {
  WILN_SEEDED_RNG();
  PointCloud c = test::plane(rng, 500, 5.0f);
  c.add_descriptor(descriptor::kNormals, 3, 0.0f, true);
  c.add_descriptor(descriptor::kNormalValid, 1, 1.0f);
  auto& N = c.descriptor(descriptor::kNormals);
  auto& V = c.descriptor(descriptor::kNormalValid);
  // Element-wise: GCC 12 warns (falsely) on a vectorized 3-float store into a MatrixXf column.
  for (Eigen::Index i = 0; i < c.size(); ++i) N(2, i) = 2.0f;  // not unit: normalized
  V(0, 3) = 0.0f;      // flagged degenerate by whoever computed it
  N(0, 5) = NAN;       // broken
  const Reference r(c, ReferenceOptions{}, true);
  EXPECT_EQ(r.degenerate_normals(), 2);
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    const auto o = i;
    const float v = r.cloud().descriptor(descriptor::kNormalValid)(0, i);
    EXPECT_EQ(v, (o == 3 || o == 5) ? 0.0f : 1.0f);
    EXPECT_NEAR(r.cloud().descriptor(descriptor::kNormals).col(i).norm(), 1.0f, 1e-6f);
  }
}

// ICP with neighbour reuse lands where ICP without it lands: with ε = 0 within rounding, with Table 1's ε = 1
// within the noise of the answer (both answers are valid ε-answers; they may pick different neighbours).
TEST(FastPaths, IcpWithFastPathsLandsWhereThePlainChainLands) {
  WILN_SEEDED_RNG();
  const PointCloud reference = test::courtyard(rng, 40000, 0.01f);
  std::uniform_real_distribution<double> t(-0.04, 0.04), a(-0.015, 0.015);
  for (double eps : {0.0, 1.0}) {
    IcpConfig fast;
    fast.reading_filters.clear();
    fast.matcher.epsilon = eps;
    IcpConfig plain = fast;
    plain.matcher.reuse_neighbours = false;
    Icp f(fast), p(plain);
    f.set_reference(reference);
    p.set_reference(reference);
    for (int trial = 0; trial < 3; ++trial) {
      const Isometry3 truth = from_xyz_rpy(t(rng), t(rng), t(rng), 0, 0, a(rng));
      const PointCloud reading = test::courtyard(rng, 15000, 0.01f).transformed(truth.inverse());
      const Isometry3 prior = truth * from_xyz_rpy(t(rng), t(rng), t(rng) / 2, 0, 0, a(rng));
      const IcpResult rf = f.register_reading(reading, prior), rp = p.register_reading(reading, prior);
      ASSERT_TRUE(rf.usable() && rp.usable()) << rf.message << " / " << rp.message;
      const PoseError d = pose_error(rf.transform, rp.transform);
      const PoseError ef = pose_error(rf.transform, truth), ep = pose_error(rp.transform, truth);
      SCOPED_TRACE("ε " + std::to_string(eps) + " trial " + std::to_string(trial));
      if (eps == 0.0) {
        EXPECT_LT(d.translation, 1e-5);
        EXPECT_LT(d.rotation, 1e-6);
        EXPECT_EQ(rf.iterations, rp.iterations);
        // The pairs agree up to neighbours within float rounding of d_max: the cache re-ranks with its own
        // distance arithmetic, nanoflann with its own (seed 801758417833603062: 95 542 vs 95 541 pairs).
        EXPECT_LE(std::abs(static_cast<double>(rf.pairs) - static_cast<double>(rp.pairs)),
                  1e-4 * static_cast<double>(rp.pairs));
      } else {
        // |ef − ep| ≤ d (triangle inequality), so this also bounds how much worse than the plain chain the fast
        // one can land. Over 120 fresh-seeded trials d was 0.21 mm median, 0.94 mm max; ef − ep ranged over
        // −0.34…+0.88 mm (a per-trial "ef < ep + 1 mm" failed 2 % of trials: both are ε-answers).
        EXPECT_LT(d.translation, 2e-3);
        EXPECT_LT(d.rotation, 0.02 * M_PI / 180);
      }
      // Against the truth: 1 cm noise on 15 000 points; both chains landed within 1.5 mm in all 240 trials.
      EXPECT_LT(ef.translation, 4e-3);
      EXPECT_LT(ep.translation, 4e-3);
      EXPECT_GT(rf.kd_reused, 0);
    }
  }
}

TEST(FastPaths, ReuseAnchorEpsilonIsReadAndBounded) {
  const auto ok = config::Document::from_string("registration: {matcher: {epsilon: 1.0, reuse_anchor_epsilon: 0.5}}", "t");
  EXPECT_DOUBLE_EQ(read_icp_config(ok.section("registration")).matcher.reuse_anchor_epsilon, 0.5);
  const auto bad = config::Document::from_string("registration: {matcher: {epsilon: 0.5, reuse_anchor_epsilon: 1.0}}", "t");
  EXPECT_THROW(read_icp_config(bad.section("registration")), ConfigError);
  MatcherOptions o;
  o.reuse_anchor_epsilon = 2.0;  // above ε = 1
  EXPECT_THROW(KdTreeMatcher{o}, ConfigError);
}
