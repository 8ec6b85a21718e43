// The per-sweep localizer: a sweep that the prior cannot place has no pose, and says so (its poses must not be
// used as the robot's: they are left at the identity).
#include <gtest/gtest.h>

#include "wiln/teach_repeat/localizer.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"

using namespace wiln;

namespace {

// One second of a robot at rest: IMU at 100 Hz, wheels at 4 Hz.
teach_repeat::Localizer at_rest() {
  teach_repeat::PipelineConfig pipeline;
  teach_repeat::Localizer loc(pipeline.localizer);
  for (int i = 0; i <= 100; ++i) {
    const double t = 0.01 * i;
    if (i % 25 == 0) loc.add_wheels(prior::WheelSample{t, 0.0, 0.0});
    prior::ImuSample s;
    s.t = t;
    s.accel = Eigen::Vector3d(0, 0, 9.81);
    loc.add_imu(s);
  }
  return loc;
}

PointCloud wall(double stamp) {
  PointCloud c(400);
  for (int i = 0; i < 400; ++i) c.points().col(i) = Eigen::Vector3f(5.0f, 0.01f * (i % 20) - 0.1f, 0.01f * (i / 20));
  c.stamp = stamp;
  return c;
}

}  // namespace

TEST(Localizer, ASweepThePriorCannotPlaceHasNoPose) {
  auto loc = at_rest();
  loc.initialize(Isometry3::Identity(), 0.5);
  PointCloud late = wall(5.0);  // four seconds after the newest IMU sample
  const auto out = loc.localize(late, nullptr);
  EXPECT_FALSE(out.accepted);
  EXPECT_FALSE(out.has_pose);
  EXPECT_FALSE(out.cause.empty());
}

TEST(Localizer, ASweepThePriorCoversHasAPoseEvenWithoutAMap) {
  auto loc = at_rest();
  loc.initialize(Isometry3::Identity(), 0.5);
  PointCloud now = wall(0.9);
  const auto out = loc.localize(now, nullptr);
  EXPECT_FALSE(out.accepted);
  EXPECT_EQ(out.cause, "no reference map");
  EXPECT_TRUE(out.has_pose);
  EXPECT_LT(out.map_robot.translation().norm(), 0.05);
}
