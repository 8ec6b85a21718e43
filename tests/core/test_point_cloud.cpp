#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/core/point_cloud.hpp"
#include "wiln/core/transform.hpp"

using namespace wiln;

TEST(PointCloud, DescriptorsFollowSelectKeepAndAppend) {
  PointCloud c(4);
  c.points() << 0, 1, 2, 3, 0, 0, 0, 0, 0, 0, 0, 0;
  c.add_descriptor(descriptor::kIntensity, 1);
  c.descriptor(descriptor::kIntensity) << 10, 11, 12, 13;
  c.add_descriptor(descriptor::kNormals, 3, 0.0f, true).row(2).setOnes();

  const std::vector<Eigen::Index> idx{3, 1};
  const PointCloud s = c.select(idx);
  ASSERT_EQ(s.size(), 2);
  EXPECT_EQ(s.point(0).x(), 3.0f);
  EXPECT_EQ(s.descriptor(descriptor::kIntensity)(0, 1), 11.0f);

  std::vector<std::uint8_t> keep{1, 0, 1, 0};
  PointCloud k = c;
  EXPECT_EQ(k.keep_if(keep), 2);
  ASSERT_EQ(k.size(), 2);
  EXPECT_EQ(k.point(1).x(), 2.0f);
  EXPECT_EQ(k.descriptor(descriptor::kIntensity)(0, 1), 12.0f);

  k.append(s);
  ASSERT_EQ(k.size(), 4);
  EXPECT_EQ(k.descriptor(descriptor::kIntensity)(0, 3), 11.0f);

  PointCloud no_desc(1);
  no_desc.points().setZero();
  EXPECT_THROW(k.append(no_desc), Error);
  EXPECT_THROW(c.descriptor("nope"), Error);
}

TEST(PointCloud, TransformRotatesDirectionsNotScalars) {
  PointCloud c(1);
  c.points().col(0) << 1, 0, 0;
  c.add_descriptor(descriptor::kNormals, 3, 0.0f, true).col(0) << 1, 0, 0;
  c.add_descriptor(descriptor::kIntensity, 1, 5.0f);
  c.transform(from_xyz_rpy(1, 2, 3, 0, 0, M_PI / 2));
  EXPECT_NEAR(c.point(0).x(), 1.0f, 1e-6);
  EXPECT_NEAR(c.point(0).y(), 3.0f, 1e-6);
  EXPECT_NEAR(c.descriptor(descriptor::kNormals)(1, 0), 1.0f, 1e-6);
  EXPECT_EQ(c.descriptor(descriptor::kIntensity)(0, 0), 5.0f);
}

TEST(PointCloud, DropInvalidCountsNanInfAndZero) {
  PointCloud c(5);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  c.points() << 1, nan, 0, inf, 2, 1, 0, 0, 0, 2, 1, 0, 0, 0, 2;
  const auto counted = c.count_invalid();
  EXPECT_EQ(counted.non_finite, 2);
  EXPECT_EQ(counted.zero, 1);
  PointCloud keep_zero = c;
  EXPECT_EQ(keep_zero.drop_invalid(false).total(), 2);
  EXPECT_EQ(keep_zero.size(), 3);
  const auto dropped = c.drop_invalid();
  EXPECT_EQ(dropped.total(), 3);
  ASSERT_EQ(c.size(), 2);
  EXPECT_EQ(c.point(1).x(), 2.0f);
}

TEST(Transform, RpyRoundTripAndPoseError) {
  WILN_SEEDED_RNG();
  std::uniform_real_distribution<double> a(-1.2, 1.2), t(-10, 10);
  for (int i = 0; i < 100; ++i) {
    const double r = a(rng), p = a(rng), y = 2.5 * a(rng);
    const Isometry3 T = from_xyz_rpy(t(rng), t(rng), t(rng), r, p, y);
    const Eigen::Vector3d rpy = rpy_of(T.linear());
    EXPECT_NEAR(rpy.x(), r, 1e-9);
    EXPECT_NEAR(rpy.y(), p, 1e-9);
    EXPECT_NEAR(rpy.z(), y, 1e-9);
    const Isometry3 d = from_xyz_rpy(0.1, 0, 0, 0, 0, 0.01);
    const PoseError e = pose_error(T * d, T);
    EXPECT_NEAR(e.rotation, 0.01, 1e-9);
  }
}

TEST(Transform, ParseMatrixRejectsBadInput) {
  EXPECT_NO_THROW(parse_matrix("1 0 0 1\n0 1 0 2\n0 0 1 3\n0 0 0 1", "m"));
  EXPECT_THROW(parse_matrix("1 0 0 1 0 1 0 2 0 0 1 3 0 0 0", "m"), FileError);
  EXPECT_THROW(parse_matrix("1 0 0 1 0 1 0 2 0 0 1 3 0 0 1 1", "m"), FileError);
  EXPECT_THROW(parse_matrix("2 0 0 1 0 1 0 2 0 0 1 3 0 0 0 1", "m"), FileError);
  EXPECT_THROW(parse_matrix("1 0 0 x 0 1 0 2 0 0 1 3 0 0 0 1", "m"), FileError);
  EXPECT_THROW(parse_xyz_rpy("1 2 3"), Error);
  EXPECT_THROW(parse_xyz_rpy("1 2 3 4 5 nan"), Error);
}
