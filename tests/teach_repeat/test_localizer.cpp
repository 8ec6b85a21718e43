// The per-sweep localizer: a sweep that the prior cannot place has no pose, and says so (its poses must not be
// used as the robot's: they are left at the identity).
#include <gtest/gtest.h>

#include <memory>

#include "wiln/registration/reference.hpp"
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

// A lidar mostly blocked (mud, a person in front of it): a handful of points that ICP would align "perfectly"
// (overlap 1, no jump) without constraining anything. Below min_reading_points it is a localization failure
// with that cause; the full sweep of the same surfaces is accepted.
TEST(Localizer, ASweepOfAHandfulOfPointsIsNotAccepted) {
  // The map: a corner of two walls and a floor, 1 cm apart; the sweep samples the same surfaces.
  PointCloud map(3 * 3600);
  Eigen::Index n = 0;
  for (int a = 0; a < 60; ++a)
    for (int b = 0; b < 60; ++b) {
      const float u = 0.1f * a - 3.0f, v = 0.05f * b;
      map.points().col(n++) = Eigen::Vector3f(5.0f, u, v - 1.0f);   // wall ahead
      map.points().col(n++) = Eigen::Vector3f(u + 2.0f, 3.0f, v - 1.0f);  // wall to the left
      map.points().col(n++) = Eigen::Vector3f(u + 2.0f, v * 2.0f - 3.0f, -1.0f);  // floor
    }
  const auto reference =
      std::make_shared<const registration::Reference>(map, registration::ReferenceOptions{}, true);
  teach_repeat::PipelineConfig pipeline;
  pipeline.localizer.icp.reading_filters.clear();  // (the sweep is not around a robot body)
  teach_repeat::Localizer loc(pipeline.localizer);
  for (int i = 0; i <= 100; ++i) {
    prior::ImuSample s;
    s.t = 0.01 * i;
    s.accel = Eigen::Vector3d(0, 0, 9.81);
    loc.add_imu(s);
    if (i % 25 == 0) loc.add_wheels(prior::WheelSample{s.t, 0.0, 0.0});
  }
  loc.initialize(Isometry3::Identity(), 0.5);
  PointCloud few(5);
  for (Eigen::Index i = 0; i < 5; ++i) few.points().col(i) = map.points().col(i * 700 + 1);
  few.stamp = 0.9;
  const auto out = loc.localize(few, reference);
  EXPECT_FALSE(out.accepted);
  EXPECT_NE(out.cause.find("only 5 reading points"), std::string::npos) << out.cause;
  PointCloud all = map;
  all.stamp = 0.9;
  const auto ok = loc.localize(all, reference);
  EXPECT_TRUE(ok.accepted) << ok.cause;
}
