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

// A corner of two walls and a floor, points 5–10 cm apart.
PointCloud corner_map() {
  PointCloud map(3 * 3600);
  Eigen::Index n = 0;
  for (int a = 0; a < 60; ++a)
    for (int b = 0; b < 60; ++b) {
      const float u = 0.1f * a - 3.0f, v = 0.05f * b;
      map.points().col(n++) = Eigen::Vector3f(5.0f, u, v - 1.0f);   // wall ahead
      map.points().col(n++) = Eigen::Vector3f(u + 2.0f, 3.0f, v - 1.0f);  // wall to the left
      map.points().col(n++) = Eigen::Vector3f(u + 2.0f, v * 2.0f - 3.0f, -1.0f);  // floor
    }
  return map;
}

// The corner as the lidar sees it from `lidar_pose` (map frame), stamped.
PointCloud seen_from(const PointCloud& map, const Isometry3& lidar_pose, double stamp) {
  PointCloud sweep = map;
  sweep.points() = (lidar_pose.inverse().cast<float>() * sweep.points().colwise().homogeneous()).eval();
  sweep.stamp = stamp;
  return sweep;
}

// Localizer settings of the jump tests: no reading filters (the sweep is not around a robot body), and a jump
// bound (0.1 m; 0.5 by default) below their 0.3 m offset, so that ICP's basin on this small corner is not the test.
teach_repeat::LocalizerConfig jump_test_config() {
  teach_repeat::PipelineConfig pipeline;
  pipeline.localizer.icp.reading_filters.clear();
  pipeline.localizer.checks.max_jump_translation = 0.1;
  return pipeline.localizer;
}

// IMU samples i·10 ms (from ≤ i ≤ to) of a robot at rest, wheels every 100 ms.
void feed_at_rest(teach_repeat::Localizer& loc, int from, int to) {
  for (int i = from; i <= to; ++i) {
    prior::ImuSample s;
    s.t = 0.01 * i;
    s.accel = Eigen::Vector3d(0, 0, 9.81);
    if (i % 10 == 0) loc.add_wheels(prior::WheelSample{s.t, 0.0, 0.0});
    loc.add_imu(s);
  }
}

// The sweep at t_sweep of a robot 0.3 m further on (x) than the prior says at t_pose: the lidar sees the map from
// there. ICP must find the jump whether or not the localizer accepts it.
teach_repeat::SweepLocalization localize_jumped(teach_repeat::Localizer& loc, const PointCloud& map,
                                                const std::shared_ptr<const registration::Reference>& reference,
                                                double t_pose, double t_sweep) {
  const Isometry3 truth = Eigen::Translation3d(0.3, 0, 0) * loc.lidar_pose(t_pose);
  PointCloud sweep = seen_from(map, truth, t_sweep);
  auto out = loc.localize(sweep, reference);
  EXPECT_TRUE(out.icp.usable()) << out.icp.message;
  EXPECT_NEAR(out.jump_translation, 0.3, 0.03);
  return out;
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
  const PointCloud map = corner_map();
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

// A stall (the driver or the localizing process stopped: no IMU, no wheels for two seconds) while the robot
// moved 0.3 m unseen. The prior holds the old pose; the first registration after the stall finds the robot
// where it is. Without the blind time that jump (beyond the bound) is refused, and so is every sweep after it (the prior
// never learns): the robot could never resume. With a live prior the same jump is still a wrong minimum.
TEST(Localizer, AJumpAfterThePriorWasBlindIsAcceptedWithinWhatTheRobotCouldMove) {
  const PointCloud map = corner_map();
  const auto reference =
      std::make_shared<const registration::Reference>(map, registration::ReferenceOptions{}, true);
  for (const int run : {0, 1, 2}) {
    const bool stall = run > 0, capped = run == 2;
    SCOPED_TRACE(capped ? "after a 2 s stall, widening capped at 0.1 m" : stall ? "after a 2 s stall" : "prior live");
    teach_repeat::LocalizerConfig config = jump_test_config();
    if (capped) config.checks.max_widening_translation = 0.1;  // 0.2 m in all: still below 0.3 m
    teach_repeat::Localizer loc(config);
    feed_at_rest(loc, 0, 100);
    loc.initialize(Isometry3::Identity(), 0.5);
    if (!stall) feed_at_rest(loc, 101, 300);
    feed_at_rest(loc, 301, 350);
    const Isometry3 truth = Eigen::Translation3d(0.3, 0, 0) * loc.lidar_pose(0.5);  // (before the correction moves)
    const auto out = localize_jumped(loc, map, reference, 0.5, 3.4);
    if (!out.icp.usable()) continue;
    if (capped) {
      EXPECT_FALSE(out.accepted);
      EXPECT_NEAR(out.bound_translation, 0.2, 1e-9);
      EXPECT_NE(out.cause.find("the prior blind for"), std::string::npos) << out.cause;
    } else if (stall) {
      // The 2 s gap, and the wheels stale until their first sample after it passes the time-jump gate (≈ 0.2 s);
      // the gyro was not read for the gap beyond max_dt.
      EXPECT_GE(out.unseen.translation_blind_s, 2.0);
      EXPECT_LE(out.unseen.translation_blind_s, 2.3);
      EXPECT_NEAR(out.unseen.imu_gap_s, 2.01 - 0.05, 0.011);
      EXPECT_NEAR(out.bound_rotation, 0.1 + 0.5, 1e-9);  // capped at max_widening_rotation
      EXPECT_TRUE(out.accepted) << out.cause;
      EXPECT_NEAR(out.map_robot.translation().x(), 0.3, 0.03);
      // Anchored again: the blind time is spent, the next sweep from the same place has no jump left.
      PointCloud again = seen_from(map, truth, 3.45);
      const auto next = loc.localize(again, reference);
      EXPECT_TRUE(next.accepted) << next.cause;
      EXPECT_LT(next.unseen.translation_blind_s, 1e-9);
      EXPECT_LT(next.jump_translation, 0.03);
    } else {
      EXPECT_LT(out.unseen.translation_blind_s, 1e-9);
      EXPECT_FALSE(out.accepted);
      EXPECT_NE(out.cause.find("jump of"), std::string::npos) << out.cause;
    }
  }
}

// A replay cannot put a recorded robot back: after an intervention it gives the pipeline its own dead-reckoned
// pose again. That pose is no better than the prior, so the widening since the last accepted registration must
// survive it (a 0.3 m jump after a 2 s stall, bound 0.1 m without widening); an operator's pose starts it again.
TEST(Localizer, ADeadReckonedPoseGivenAgainKeepsTheWidenedJumpBound) {
  const PointCloud map = corner_map();
  const auto reference =
      std::make_shared<const registration::Reference>(map, registration::ReferenceOptions{}, true);
  for (const bool dead_reckoned : {true, false}) {
    SCOPED_TRACE(dead_reckoned ? "dead-reckoned pose" : "operator's pose");
    teach_repeat::Localizer loc(jump_test_config());
    feed_at_rest(loc, 0, 100);
    feed_at_rest(loc, 301, 350);  // after a 2 s stall
    loc.initialize(Isometry3::Identity(), 0.5);
    loc.initialize(loc.robot_pose(3.4), 3.4, dead_reckoned);  // the same pose, given again after the stall
    const auto out = localize_jumped(loc, map, reference, 3.4, 3.4);
    if (dead_reckoned) {
      EXPECT_GE(out.unseen.translation_blind_s, 2.0);
      EXPECT_TRUE(out.accepted) << out.cause;
    } else {
      EXPECT_LT(out.unseen.translation_blind_s, 1e-9);
      EXPECT_NEAR(out.bound_translation, 0.1, 1e-9);
      EXPECT_FALSE(out.accepted);
    }
  }
}

// A teach driven on through 20 m of rejected sweeps (a blocked lidar): the wheels slipped, the prior is 0.3 m
// off when the lidar sees again. The bound grows with the distance the prior integrated since the last accepted
// registration (drift_per_metre), so that first good registration is taken; with a bound that does not grow
// (drift_per_metre 0), it and every sweep after it would be refused for good.
TEST(Localizer, AJumpAfterALongStretchWithoutRegistrationIsAcceptedWithinTheOdometryDrift) {
  const PointCloud map = corner_map();
  const auto reference =
      std::make_shared<const registration::Reference>(map, registration::ReferenceOptions{}, true);
  for (const double drift : {0.05, 0.0}) {
    SCOPED_TRACE("drift_per_metre " + std::to_string(drift));
    teach_repeat::LocalizerConfig config = jump_test_config();
    config.checks.drift_per_metre = drift;
    teach_repeat::Localizer loc(config);
    for (int i = 0; i <= 2100; ++i) {  // 1 s at rest, then backwards at 1 m/s, away from the corner, for 20 s
      prior::ImuSample s;
      s.t = 0.01 * i;
      s.accel = Eigen::Vector3d(0, 0, 9.81);
      const double v = i > 100 ? -1.0 : 0.0;
      if (i % 10 == 0) loc.add_wheels(prior::WheelSample{s.t, v, v});
      loc.add_imu(s);
      if (i == 100) loc.initialize(Isometry3::Identity(), 0.5);
    }
    const double t = 20.9;
    const Isometry3 prior = loc.lidar_pose(t);
    ASSERT_NEAR(prior.translation().x() - loc.lidar_pose(0.5).translation().x(), -19.8, 0.05);
    const Isometry3 truth = Eigen::Translation3d(0.3, 0, 0) * prior;
    PointCloud sweep = seen_from(map, truth, t);
    const auto out = loc.localize(sweep, reference);
    ASSERT_TRUE(out.icp.usable()) << out.icp.message;
    EXPECT_NEAR(out.jump_translation, 0.3, 0.03);
    EXPECT_NEAR(out.unseen.travelled_m, 19.8, 0.02);  // at the sweep's time: the wheels moving from 1.1 s to 20.9 s
    EXPECT_LT(out.unseen.translation_blind_s, 1e-9);
    if (drift > 0) {
      EXPECT_TRUE(out.accepted) << out.cause;
      EXPECT_NEAR((out.map_lidar.translation() - truth.translation()).norm(), 0.0, 0.03);
    } else {
      EXPECT_FALSE(out.accepted);
      EXPECT_NE(out.cause.find("after 19.8"), std::string::npos) << out.cause;
    }
  }
}
