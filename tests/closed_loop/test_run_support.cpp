// The ground-truth measurements of a run (closed_loop/run_support): the true cross-track error is measured on
// the segment the controller follows, so that a round trip whose passes overlap is measured pass by pass.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>

#include "wiln/closed_loop/run_support.hpp"
#include "wiln/closed_loop/truth_buffer.hpp"
#include "wiln/control/oe_controller.hpp"
#include "test_support.hpp"

using namespace wiln;

namespace {

// A round trip as a teach of path C records it: out along +x from (1, 0) to (20, 0), then back along −x to
// (0, 0), one metre past where it started. Poses every 5 cm (d_ref), two segments, both driven forwards.
ReferenceTrajectory round_trip() {
  ReferenceTrajectory t;
  auto add = [&](double x, double yaw, int segment) {
    ReferencePose p;
    p.t = static_cast<double>(t.size()) * 0.05;
    p.pose = Isometry3::Identity();
    p.pose.translation() = Eigen::Vector3d(x, 0, 0);
    p.pose.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    p.segment = segment;
    t.push_back(p);
  };
  for (int i = 0; i <= 380; ++i) add(1.0 + 0.05 * i, 0.0, 0);
  for (int i = 0; i <= 400; ++i) add(20.0 - 0.05 * i, std::numbers::pi, 1);
  return t;
}

}  // namespace

TEST(RunSupport, TrueCrossTrackFollowsTheControllersSegmentOnARoundTrip) {
  const control::ReferencePath path(round_trip());
  ASSERT_EQ(path.segments().size(), 2u);
  // The robot drives the whole trip 0.05 m left of its path; the controller switches to the return segment
  // at the turn.
  const double offset = 0.05;
  std::optional<control::Projection> proj, stuck;
  control::ControlDiagnostics diag;
  double worst = 0, worst_stuck = 0;
  for (double s = 0; s <= 39.0 + 1e-9; s += 0.1) {
    const bool out = s <= 19.0;
    control::Pose2D robot;
    robot.x = out ? 1.0 + s : 20.0 - (s - 19.0);
    robot.y = out ? offset : -offset;
    robot.yaw = out ? 0.0 : std::numbers::pi;
    diag.segment = out ? 0 : 1;
    diag.index = out ? static_cast<std::size_t>(std::lround(s / 0.05)) : 381 + static_cast<std::size_t>(std::lround((s - 19.0) / 0.05));
    proj = closed_loop::detail::project_truth(path, robot, proj, diag);
    EXPECT_EQ(proj->segment, diag.segment) << "at s = " << s;
    worst = std::max(worst, std::abs(proj->cross_track - offset));
    // What a projection that never leaves its first segment measures (the defect this replaces).
    control::ControlDiagnostics first;
    stuck = closed_loop::detail::project_truth(path, robot, stuck, first);
    worst_stuck = std::max(worst_stuck, std::abs(stuck->cross_track - offset));
  }
  EXPECT_LT(worst, 1e-9);
  // The last metre of the return lies beyond the first segment's start: measured against it, the error grows
  // to the distance from that start (≈ 1 m at the goal).
  EXPECT_GT(worst_stuck, 0.9);
}

TEST(RunSupport, TrueCrossTrackStartsGloballyAndKeepsToItsSegment) {
  const control::ReferencePath path(round_trip());
  control::ControlDiagnostics diag;  // before the pose is given: segment 0, index 0
  control::Pose2D robot{1.2, 0.3, 0.0};
  const auto p = closed_loop::detail::project_truth(path, robot, std::nullopt, diag);
  EXPECT_EQ(p.segment, 0u);
  EXPECT_NEAR(p.cross_track, 0.3, 1e-9);
  EXPECT_NEAR(p.s, 0.2, 1e-9);
}

TEST(RunSupport, TruthIsKnownOnlyWhereTheStreamCoversIt) {
  closed_loop::TruthBuffer truth;
  auto at_x = [](double x) {
    Isometry3 T = Isometry3::Identity();
    T.translation().x() = x;
    return T;
  };
  for (int i = 0; i <= 10; ++i) truth.add(0.1 * i, at_x(0.1 * i));  // 0 … 1 s, 10 Hz
  truth.add(5.0, at_x(5.0));                                      // then a 4 s drop-out
  ASSERT_TRUE(truth.covered(0.55));
  EXPECT_NEAR(truth.covered(0.55)->translation().x(), 0.55, 1e-12);
  EXPECT_TRUE(truth.covered(-0.05));   // within the edge tolerance
  EXPECT_FALSE(truth.covered(-0.5));   // before the stream
  EXPECT_FALSE(truth.covered(3.0));    // inside the drop-out: no frozen pose
  EXPECT_TRUE(truth.covered(5.05));
  EXPECT_FALSE(truth.covered(7.0));    // after the stream ended
  // `at` still clamps (the simulator's truth, which covers every step).
  EXPECT_NEAR(truth.at(7.0).translation().x(), 5.0, 1e-12);
}

TEST(RunSupport, AResumeAlongTheReturnLegStaysOnIt) {
  // The reposition case of a round trip: the robot is put back on the return leg (0.05 m off the centreline,
  // facing the way back). A global projection takes the return leg because the robot faces along it (the
  // heading gate); put down askew (yaw 1.2 rad: within 90° of the outbound leg only) it takes the outbound leg.
  // A resume at the arc length where it stopped keeps it on the return leg either way.
  const control::ReferencePath path(round_trip());
  const control::Pose2D robot{10.0, 0.05, std::numbers::pi};
  control::OrthogonalExponentialController global(path);
  global.reset();
  EXPECT_EQ(global.update(robot).diagnostics.segment, 1u);
  control::OrthogonalExponentialController across(path);
  across.reset();
  EXPECT_EQ(across.update({10.0, 0.05, 1.2}).diagnostics.segment, 0u);
  control::OrthogonalExponentialController resumed_across(path);
  resumed_across.reset(path.segments()[1].s_begin + 10.0);
  EXPECT_EQ(resumed_across.update({10.0, 0.05, 1.2}).diagnostics.segment, 1u);
  control::OrthogonalExponentialController resumed(path);
  const double s_stop = path.segments()[1].s_begin + 10.0;  // x = 10 on the return leg
  resumed.reset(s_stop);
  const auto out = resumed.update(robot);
  EXPECT_EQ(out.diagnostics.segment, 1u);
  EXPECT_NEAR(out.diagnostics.s, s_stop, 0.1);
  EXPECT_NEAR(out.diagnostics.cross_track, 0.05, 1e-9);
}

TEST(RunSupport, TruthTrackedFromWhereTheOperatorPutTheRobot) {
  // The operator puts the robot on the true taught pose j of the return leg at x = 1.5, where the outbound leg
  // passes too: tracked from j, the truth stays on the return leg; projected globally with the robot put down
  // askew (yaw 1.2 rad: within 90° of the outbound leg only) it takes the outbound one.
  const control::ReferencePath path(round_trip());
  const std::size_t j = 381 + 370;  // return leg: x = 20 − 0.05·370 = 1.5
  ASSERT_NEAR(path.poses()[j].x, 1.5, 1e-9);
  const control::Pose2D robot{1.5, 0.0, 1.2};
  const auto anchor = path.anchor(j);
  EXPECT_EQ(anchor.segment, 1u);
  EXPECT_DOUBLE_EQ(anchor.s, path.poses()[j].s);
  control::ControlDiagnostics controller;  // from before the intervention: the return leg, near j
  controller.segment = 1;
  controller.index = j - 2;
  const auto p = closed_loop::detail::project_truth(path, robot, anchor, controller);
  EXPECT_EQ(p.segment, 1u);
  EXPECT_NEAR(p.s, path.poses()[j].s, 1e-6);
  EXPECT_LT(p.cross_track, 1e-9);
  EXPECT_EQ(closed_loop::detail::project_truth(path, robot, std::nullopt, controller).segment, 0u);  // global
  // A pose given with its segment stays there; the first pose of each segment is found as well.
  EXPECT_EQ(path.anchor(10, 0).segment, 0u);
  EXPECT_EQ(path.anchor(380, 99).segment, 0u);
  EXPECT_EQ(path.anchor(381, 99).segment, 1u);
}

TEST(RunSupport, DistanceIgnoresJitterAtRestAndCountsMotion) {
  WILN_SEEDED_RNG();
  std::normal_distribution<double> jitter(0.0, 0.003);  // 3 mm per sweep: an ICP estimate at rest
  closed_loop::detail::DistanceCounter at_rest;
  for (int i = 0; i < 6000; ++i) at_rest.add(Eigen::Vector2d(jitter(rng), jitter(rng)));  // ten minutes at 10 Hz
  EXPECT_LT(at_rest.total(), 0.1);
  // A slow drive (0.2 m/s: 2 cm per sweep) along a circle of radius 10 m, with the same jitter: counted to within
  // one step of the arc length.
  closed_loop::detail::DistanceCounter driving;
  const double arc = 0.02;
  for (int i = 0; i <= 1000; ++i) {
    const double a = arc * i / 10.0;
    driving.add(Eigen::Vector2d(10 * std::cos(a) + jitter(rng), 10 * std::sin(a) + jitter(rng)));
  }
  EXPECT_NEAR(driving.total(), 20.0, 0.1);
  // Exact counting (step 0) and a jump that is not counted.
  closed_loop::detail::DistanceCounter exact(0.0);
  exact.add({0, 0});
  exact.add({0.001, 0});
  exact.jump_to({5, 0});
  exact.add({5, 0.002});
  EXPECT_NEAR(exact.total(), 0.003, 1e-12);
}

// The repeat's truth is compared in the map's local frame at the controller's reference pose: a robot standing
// exactly where the teach's true path was at pose i is where the teach believed pose i was, whatever drift the
// map has accumulated by then; an index past the end is the last pose.
TEST(RunSupport, TruthInTheLocalMapFrameAndOnlyForSweepsWithAPose) {
  WILN_SEEDED_RNG();
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ReferenceTrajectory path, truth_path;
  for (int i = 0; i < 50; ++i) {
    ReferencePose p;
    p.t = 0.1 * i;
    p.pose = from_xyz_rpy(0.5 * i + u(rng), u(rng), 0.1 * u(rng), 0.02 * u(rng), 0.02 * u(rng), u(rng));
    path.push_back(p);
    // The true path: the estimate plus a drift that grows along it (0.4 m and 0.1 rad of yaw by the end).
    ReferencePose q = p;
    q.pose = from_xyz_rpy(0.008 * i, -0.004 * i, 0.0, 0, 0, 0.002 * i) * p.pose;
    truth_path.push_back(q);
  }
  for (std::size_t i : {std::size_t{0}, std::size_t{17}, std::size_t{49}}) {
    const Isometry3 m = closed_loop::detail::truth_in_local_map(path, truth_path, i, truth_path[i].pose);
    EXPECT_LT((m.translation() - path[i].pose.translation()).norm(), 1e-9) << i;
    EXPECT_LT((m.linear() - path[i].pose.linear()).norm(), 1e-9) << i;
    // 0.3 m beside the true pose at i is 0.3 m beside pose i in the map, not 0.3 m plus the drift.
    const Isometry3 beside = truth_path[i].pose * from_xyz_rpy(0, 0.3, 0, 0, 0, 0);
    const Isometry3 b = closed_loop::detail::truth_in_local_map(path, truth_path, i, beside);
    EXPECT_NEAR((b.translation() - path[i].pose.translation()).norm(), 0.3, 1e-9) << i;
  }
  const Isometry3 past = closed_loop::detail::truth_in_local_map(path, truth_path, 1000, truth_path[49].pose);
  EXPECT_LT((past.translation() - path[49].pose.translation()).norm(), 1e-9);

  analysis::SweepRecord row;
  teach_repeat::SweepLocalization loc;
  loc.map_robot = from_xyz_rpy(1, 2, 0, 0, 0, 0);
  loc.has_pose = false;  // deskew or the prior failed: map_robot is not an estimate
  closed_loop::detail::add_localization_error(row, loc, Isometry3::Identity());
  EXPECT_TRUE(std::isnan(row.localization_error));
  loc.has_pose = true;
  closed_loop::detail::add_localization_error(row, loc, from_xyz_rpy(1, 2.25, 0, 0, 0, 0));
  EXPECT_NEAR(row.localization_error, 0.25, 1e-12);
}

// While the controller turns the robot in place, the true projection is not heading-gated either: at the start
// of a segment that curves round, a yaw mid-turn agrees with the curve's edges within a metre and would pull
// the true projection onto them (a spurious true cross-track of up to 1 m).
TEST(RunSupport, TrueProjectionUngatedWhileTurningInPlace) {
  ReferenceTrajectory t;
  auto add = [&](double x, double y, double yaw) {
    ReferencePose p;
    p.t = static_cast<double>(t.size()) * 0.05;
    p.pose = from_xyz_rpy(x, y, 0, 0, 0, yaw);
    t.push_back(p);
  };
  for (int i = 0; i <= 6; ++i) add(0.05 * i, 0.0, 0.0);  // 0.3 m straight east
  for (int i = 1; i <= 188; ++i) {                         // then a left turn of radius 3 m through 180°
    const double a = 0.05 * i / 3.0;
    add(0.3 + 3.0 * std::sin(a), 3.0 - 3.0 * std::cos(a), a);
  }
  const control::ReferencePath path(t);
  const auto start = path.anchor(0, 0);
  control::ControlDiagnostics controller;  // on segment 0, at its start
  // Turning in place, 1.65 rad off the start's heading: within 90° of the curve's edges from 0.54 m in.
  const control::Pose2D robot{0.0, 0.0, 1.65};
  const auto ungated = closed_loop::detail::project_truth(path, robot, start, controller, false);
  EXPECT_LT(ungated.s, 0.05);
  EXPECT_LT(ungated.cross_track, 1e-9);
  const auto gated = closed_loop::detail::project_truth(path, robot, start, controller, true);
  EXPECT_GT(gated.s, 0.5) << "the geometry no longer exercises the gate";
}
