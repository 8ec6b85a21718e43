// Trajectory buffer (issue 3: "Interpolation: exact at samples, continuous between them, correct across the
// ±π yaw wrap"; bounded extrapolation, clear error before the start, relative motion).
#include <gtest/gtest.h>

#include <cmath>

#include "prior_sim.hpp"
#include "wiln/core/error.hpp"
#include "wiln/prior/trajectory_buffer.hpp"

using namespace wiln;
using namespace wiln::prior;

namespace {
constexpr double kDeg = M_PI / 180.0;

// 100 Hz samples of a constant-twist motion.
TrajectoryBuffer sampled(const sim::Motion& m, double t0, double t1, TrajectoryOptions o = {}) {
  TrajectoryBuffer b(o);
  for (int k = 0; t0 + k * 0.01 <= t1 + 1e-9; ++k) b.push(t0 + k * 0.01, m.pose(t0 + k * 0.01));
  return b;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}
}  // namespace

TEST(TrajectoryBuffer, ExactAtSamples) {
  sim::Motion m;
  m.T0 = from_xyz_rpy(1, 2, 3, 0.1, -0.2, 3.0);
  m.v = {1.2, 0.1, 0};
  m.w = {0.1, 0.2, 1.0};
  const TrajectoryBuffer b = sampled(m, 5.0, 7.0);
  for (const auto& p : b.poses()) {
    const PoseError e = pose_error(b.at(p.t), m.pose(p.t));
    EXPECT_LT(e.translation, 1e-12);
    EXPECT_LT(e.rotation, 1e-7);  // quaternion round trip of the stored pose only
    EXPECT_TRUE(b.at(p.t).isApprox(p.isometry(), 0.0));  // bit-exact return of the stored sample
  }
}

TEST(TrajectoryBuffer, BetweenSamplesFollowsTheGeodesicAndIsContinuous) {
  sim::Motion m;
  m.v = {1.0, 0, 0};
  m.w = {0, 0, 1.0};  // a yaw-only rotation: slerp between samples is exactly the true rotation
  const TrajectoryBuffer b = sampled(m, 0.0, 1.0);
  double worst_rot = 0, worst_trans = 0, worst_jump = 0;
  Isometry3 prev = b.at(0.0);
  for (int k = 1; k <= 100000; ++k) {
    const double t = k * 1e-5;
    const Isometry3 T = b.at(t);
    const PoseError e = pose_error(T, m.pose(t));
    worst_rot = std::max(worst_rot, e.rotation);
    worst_trans = std::max(worst_trans, e.translation);
    const PoseError j = pose_error(T, prev);
    worst_jump = std::max(worst_jump, j.translation + j.rotation);
    prev = T;
  }
  std::cout << "[ measured ] interpolation of a 1 m/s, 1 rad/s arc at 100 Hz: rotation " << worst_rot
            << " rad, translation (chord) " << worst_trans << " m, largest step between t and t+10 us " << worst_jump << "\n";
  EXPECT_LT(worst_rot, 1e-9);
  // Lerp on a chord of an arc: sagitta r·(ω dt)²/8 = 1.25e-5 m.
  EXPECT_LT(worst_trans, 1.3e-5);
  // Continuity: 10 µs of a 1 m/s, 1 rad/s motion moves ≤ 1e-5 m + 1e-5 rad; no jumps at sample boundaries.
  EXPECT_LT(worst_jump, 2.1e-5);
}

TEST(TrajectoryBuffer, YawWrapAtPlusMinusPi) {
  TrajectoryBuffer b;
  b.push(0.0, from_xyz_rpy(0, 0, 0, 0, 0, 179 * kDeg));
  b.push(0.01, from_xyz_rpy(1, 0, 0, 0, 0, -179 * kDeg));
  const Isometry3 mid = b.at(0.005);
  // Halfway between +179° and −179° is ±180° (2° of travel), not 0° (358°).
  EXPECT_NEAR(std::abs(yaw_of(mid.linear())), M_PI, 1e-9);
  EXPECT_NEAR(yaw_of(b.at(0.0025).linear()), 179.5 * kDeg, 1e-9);
  EXPECT_NEAR(yaw_of(b.at(0.0075).linear()), -179.5 * kDeg, 1e-9);
  EXPECT_NEAR(mid.translation().x(), 0.5, 1e-12);
  // Same with the quaternions stored with opposite signs (q and −q are one rotation).
  StampedPose a, c;
  a.t = 0;
  a.q = Eigen::Quaterniond(Eigen::AngleAxisd(179 * kDeg, Eigen::Vector3d::UnitZ()));
  c.t = 1;
  c.q = Eigen::Quaterniond(Eigen::AngleAxisd(-179 * kDeg, Eigen::Vector3d::UnitZ()));
  c.q.coeffs() = -c.q.coeffs();
  EXPECT_NEAR(std::abs(yaw_of(interpolate(a, c, 0.5).q.toRotationMatrix())), M_PI, 1e-9);
}

TEST(TrajectoryBuffer, ExtrapolationIsExplicitAndBounded) {
  sim::Motion m;
  m.v = {1.0, 0, 0};
  m.w = {0, 0, 0.5};
  TrajectoryOptions o;
  o.max_extrapolation = 0.1;
  {
    const TrajectoryBuffer b = sampled(m, 0.0, 1.0, o);  // constant velocity (the default)
    const PoseError e = pose_error(b.at(1.05), m.pose(1.05));
    EXPECT_LT(e.rotation, 1e-9);  // a constant twist continued is the truth up to the chord
    EXPECT_LT(e.translation, 1e-3);
    EXPECT_FALSE(b.covers(1.11));
    const std::string msg = message_of([&] { b.at(1.2); });
    EXPECT_NE(msg.find("0.200 s past the prior's end"), std::string::npos) << msg;
    EXPECT_NE(msg.find("extrapolation limit (0.100 s)"), std::string::npos) << msg;
  }
  {
    o.extrapolation = Extrapolation::Hold;
    const TrajectoryBuffer b = sampled(m, 0.0, 1.0, o);
    EXPECT_TRUE(b.at(1.08).isApprox(b.at(1.0), 0.0));
  }
  {
    o.extrapolation = Extrapolation::None;
    const TrajectoryBuffer b = sampled(m, 0.0, 1.0, o);
    EXPECT_NE(message_of([&] { b.at(1.001); }).find("extrapolation is disabled"), std::string::npos);
    EXPECT_NO_THROW(b.at(1.0));
  }
}

TEST(TrajectoryBuffer, ClearErrorsBeforeStartInGapsAndWhenEmpty) {
  TrajectoryBuffer b;
  EXPECT_NE(message_of([&] { b.at(0.0); }).find("no prior pose yet"), std::string::npos);
  b.push(10.0, Isometry3::Identity());
  b.push(10.01, Isometry3::Identity());
  b.push(11.01, Isometry3::Identity());  // a 1 s IMU dropout
  const std::string before = message_of([&] { b.at(9.5); });
  EXPECT_NE(before.find("before the prior's start (10.000000 s"), std::string::npos) << before;
  const std::string gap = message_of([&] { b.at(10.5); });
  EXPECT_NE(gap.find("1.000 s gap"), std::string::npos) << gap;
  EXPECT_NO_THROW(b.at(11.01));
  EXPECT_NO_THROW(b.at(10.01));
  EXPECT_THROW(b.push(11.01, Isometry3::Identity()), Error);  // duplicate stamp
  EXPECT_THROW(b.push(11.5, Isometry3(Eigen::Translation3d(NAN, 0, 0))), Error);
}

TEST(TrajectoryBuffer, RelativeMotionBetweenTwoTimes) {
  sim::Motion m;
  m.T0 = from_xyz_rpy(5, -3, 1, 0.05, 0.02, 2.0);
  m.v = {1.0, 0, 0};
  m.w = {0, 0, 1.0};
  const TrajectoryBuffer b = sampled(m, 0.0, 2.0);
  // In the body frame at t_from the motion of a constant twist depends on Δt only: T0 plays no part.
  sim::Motion local;
  local.v = m.v;
  local.w = m.w;
  const PoseError e = pose_error(b.relative(0.5, 1.5), local.pose(1.0));
  EXPECT_LT(e.translation, 2e-5);
  EXPECT_LT(e.rotation, 1e-9);
}

TEST(TrajectoryBuffer, BoundedHistoryOnline) {
  TrajectoryOptions o;
  o.max_duration = 1.0;
  TrajectoryBuffer b(o);
  for (int k = 0; k <= 500; ++k) b.push(k * 0.01, Isometry3::Identity());
  EXPECT_NEAR(b.start_time(), 4.0, 1e-9);
  EXPECT_LE(b.size(), 102u);
}
