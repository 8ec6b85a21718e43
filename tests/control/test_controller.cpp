// The OE controller (report §3.5, eqs. 3–4) in closed loop with a kinematic unicycle.
#include <gtest/gtest.h>

#include <cmath>

#include "fixtures.hpp"
#include "test_support.hpp"
#include "wiln/control/oe_controller.hpp"
#include "wiln/control/reference_path_recorder.hpp"
#include "wiln/core/error.hpp"
#include "wiln/core/statistics.hpp"

using namespace wiln;
using namespace wiln::control;
using namespace wiln::control::test;

namespace {
constexpr double kDt = 0.05;  // 20 Hz control

double distance_to_end(const ReferencePath& p, const Pose2D& r) {
  return std::hypot(r.x - p.poses().back().x, r.y - p.poses().back().y);
}
}  // namespace

TEST(Controller, EquationsAtOnePose) {
  // Path along +x, robot 0.5 m left, yaw +0.1: x_n = 0.5, θ_e = −0.1, φ_c = atan(−0.2).
  OrthogonalExponentialController ctl(ReferencePath(make_trajectory(line(0, 0, 0, 20.0))));
  const ControlOutput o = ctl.update(Pose2D{5.0, 0.5, 0.1});
  EXPECT_EQ(o.status, ControlStatus::Following);
  EXPECT_NEAR(o.diagnostics.x_n, 0.5, 1e-9);
  EXPECT_NEAR(o.diagnostics.theta_e, -0.1, 1e-12);
  EXPECT_NEAR(o.diagnostics.phi_c, std::atan(-0.4 * 0.5), 1e-12);
  EXPECT_NEAR(o.command.omega, std::max(-1.0, 3.0 * (std::atan(-0.2) - 0.1)), 1e-12);  // clamped to −ω_m
  EXPECT_NEAR(o.diagnostics.d_g, 15.0, 1e-9);
  EXPECT_NEAR(o.command.v, 1.5 * std::exp(-0.5 / 15.0), 1e-9);
  // A jump of 14.5 m ahead is beyond the projection window: the closest pose searched is > τ_w away.
  EXPECT_EQ(ctl.update(Pose2D{19.5, 0.0, 0.0}).status, ControlStatus::SafetyStop);
  // Near the goal the speed law hits v_min: 1.5·exp(−0.5/d_g) < 0.5 for d_g < 0.5/ln 3 = 0.455 m.
  OrthogonalExponentialController near(ReferencePath(make_trajectory(line(0, 0, 0, 20.0))));
  EXPECT_NEAR(near.update(Pose2D{19.5, 0.0, 0.0}).command.v, 1.5 * std::exp(-1.0), 1e-9);
  const ControlOutput n = near.update(Pose2D{19.6, 0.0, 0.0});
  EXPECT_NEAR(n.command.v, 0.5, 1e-12);
  EXPECT_NEAR(n.command.omega, 0.0, 1e-12);
}

TEST(Controller, StraightLineOffsetConvergesWithoutOvershoot) {
  // The 1 m initial offset is τ_w itself: between two poses the closest one is already farther than 1 m, and a
  // lagging vehicle would be safety-stopped before it moves. τ_w = 2 m here, to test the convergence alone.
  ControllerConfig c;
  c.tau_w = 2.0;
  for (const double tau : {0.0, 0.1, 0.2}) {
    SCOPED_TRACE("response time constant " + std::to_string(tau));
    const ReferencePath path(make_trajectory(line(0, 0, 0, 60.0)));
    OrthogonalExponentialController ctl(path, c);
    Unicycle car({0.0, 1.0, 0.0});
    car.tau = tau;
    car.latency_steps = tau > 0 ? 1 : 0;
    const Trace tr = run(ctl, car, kDt, 200);
    EXPECT_EQ(tr.final_status, ControlStatus::GoalReached);
    double min_xn = 1, converged_at = -1;
    for (std::size_t i = 0; i < tr.outputs.size(); ++i) {
      const auto& d = tr.outputs[i].diagnostics;
      min_xn = std::min(min_xn, d.x_n);
      if (converged_at < 0 && std::abs(d.x_n) < 0.02) converged_at = tr.poses[i].x;
    }
    // Linearized: ẍ + K_h ẋ + K_h k v x = 0, ζ = 1.12: no overshoot (measured: none, with or without lag).
    EXPECT_GT(min_xn, -0.01);
    // Slow pole −0.83 /s: 1 m → 2 cm in ≈ 5 s, ≈ 8 m at 1.5 m/s (measured 8.0–8.1 m).
    EXPECT_GT(converged_at, 6.0);
    EXPECT_LT(converged_at, 10.0);
    EXPECT_LT(distance_to_end(path, tr.poses.back()), 0.15 + 1e-9);
  }
}

TEST(Controller, SteadyOffsetOnACircleMatchesTheControlLaw) {
  // 1.5 laps of a 10 m circle (the second half-lap retraces the first: the windowed projection must stay on
  // the current lap). At equilibrium θ_e = 0 and ω = v/(R − x_n) = K_h·φ_c, so
  // x_n = −tan(v / (K_h (R − x_n))) / k ≈ −0.1235 m (outside the turn) at v = 1.49 m/s.
  const double R = 10.0;
  const ReferencePath path(make_trajectory(arc(0, 0, 0, R, true, 3 * kPi * R)));
  OrthogonalExponentialController ctl(path);
  Unicycle car{{0.0, 0.0, 0.0}};
  const Trace tr = run(ctl, car, kDt, 200);
  EXPECT_EQ(tr.final_status, ControlStatus::GoalReached);
  int n = 0;
  double max_dev = 0;
  for (const auto& o : tr.outputs) {
    const auto& d = o.diagnostics;
    if (d.s < 20 || d.d_goal < 15) continue;  // transient, and the slowdown before the goal
    const double v = o.command.v;
    double xn = -0.12;
    for (int it = 0; it < 20; ++it) xn = -std::tan(v / (3.0 * (R - xn))) / 0.4;
    max_dev = std::max(max_dev, std::abs(d.x_n - xn));
    ++n;
  }
  ASSERT_GT(n, 500);
  EXPECT_LT(max_dev, 0.005);
  // Travelled the whole 1.5 laps (did not finish at the overlap).
  EXPECT_GT(tr.outputs.back().diagnostics.s, 3 * kPi * R - 0.5);
}

TEST(Controller, SCurveStaysWithinTheSteadyOffsetBound) {
  // Straight, 12 m left arc R = 8, 12 m right arc R = 8, straight. The steady offset on R = 8 at 1.5 m/s is
  // tan(1.5/(3·8))/0.4 = 0.156 m; the overdamped loop moves between ±0.156 without overshooting it by much.
  auto p = line(0, 0, 0, 10.0);
  p = concat(p, arc(p.back().x, p.back().y, p.back().heading, 8.0, true, 12.0));
  p = concat(p, arc(p.back().x, p.back().y, p.back().heading, 8.0, false, 12.0));
  p = concat(p, line(p.back().x, p.back().y, p.back().heading, 10.0));
  const ReferencePath path(make_trajectory(p));
  OrthogonalExponentialController ctl(path);
  Unicycle car{{0.0, 0.0, 0.0}};
  const Trace tr = run(ctl, car, kDt, 200);
  EXPECT_EQ(tr.final_status, ControlStatus::GoalReached);
  double max_ct = 0;
  for (const auto& o : tr.outputs) max_ct = std::max(max_ct, o.diagnostics.cross_track);
  EXPECT_GT(max_ct, 0.12);  // the curvature does push the robot out
  EXPECT_LT(max_ct, 0.156 * 1.05);  // measured 0.150
  EXPECT_LT(distance_to_end(path, tr.poses.back()), 0.15 + 1e-9);
}

TEST(Controller, FollowsABackwardsSegmentAfterAReversal) {
  // Forwards 10 m east, then backwards 8 m along a left curve (three-point-turn style). The reversal point is
  // a segment end: the robot stops there and drives back with v < 0.
  ReferenceTrajectory t = make_trajectory(line(0, 0, 0, 10.0));
  const auto back = arc(10, 0, kPi, 10.0, false, 8.0);  // travel direction west, curving north
  append(t, make_trajectory(back, -1, 1, 10.0));
  const ReferencePath path(t);
  OrthogonalExponentialController ctl(path);
  Unicycle car{{0.0, 0.2, 0.0}};
  const Trace tr = run(ctl, car, kDt, 200);
  EXPECT_EQ(tr.final_status, ControlStatus::GoalReached);
  double min_v = 0, max_ct_back = 0;
  for (std::size_t i = 0; i < tr.outputs.size(); ++i) {
    const auto& o = tr.outputs[i];
    if (o.diagnostics.segment == 1) {
      EXPECT_LE(o.command.v, 0.0);
      min_v = std::min(min_v, o.command.v);
      if (o.diagnostics.s > path.segments()[1].s_begin + 1.0) max_ct_back = std::max(max_ct_back, o.diagnostics.cross_track);
    } else {
      EXPECT_GE(o.command.v, 0.0);
    }
  }
  EXPECT_LT(min_v, -1.0);  // really drove backwards at speed
  EXPECT_LT(max_ct_back, 0.15);
  EXPECT_LT(distance_to_end(path, tr.poses.back()), 0.15 + 1e-9);
  // Backwards the robot faces away from its travel: yaw ≈ path heading + π.
  const auto& last = tr.poses.back();
  EXPECT_LT(std::abs(wrap_angle(last.yaw + kPi - path.poses().back().heading)), 0.1);
}

TEST(Controller, OutAndBackOnTheSameLineWithAReversal) {
  // Forwards 10 m, then backwards over the same 10 m: both legs coincide, the segment keeps the projection on
  // the right one.
  ReferenceTrajectory t = make_trajectory(line(0, 0, 0, 10.0));
  std::vector<Sample2D> back = line(10, 0, kPi, 10.0);
  append(t, make_trajectory(back, -1, 1, 10.0));
  const ReferencePath path(t);
  OrthogonalExponentialController ctl(path);
  Unicycle car{{0.0, 0.0, 0.0}};
  const Trace tr = run(ctl, car, kDt, 100);
  EXPECT_EQ(tr.final_status, ControlStatus::GoalReached);
  double max_x = 0;
  for (const auto& p : tr.poses) max_x = std::max(max_x, p.x);
  EXPECT_GT(max_x, 9.85);  // went to the far end before reversing
  EXPECT_LT(distance_to_end(path, tr.poses.back()), 0.15 + 1e-9);
}

TEST(Controller, FollowsTheReversedPathForwards) {
  // An L-shaped path taught forwards, repeated from its end: the robot faces back along it and drives forwards.
  auto p = line(0, 0, 0, 10.0);
  p = concat(p, arc(p.back().x, p.back().y, 0, 5.0, true, 5 * kPi / 2));
  p = concat(p, line(p.back().x, p.back().y, kPi / 2, 10.0));
  const ReferencePath taught(make_trajectory(p));
  const ReferencePath back = taught.reversed();
  OrthogonalExponentialController ctl(back);
  const auto& start = back.poses().front();
  EXPECT_NEAR(wrap_angle(start.heading + kPi / 2), 0.0, 1e-9);  // heading south
  Unicycle car{{start.x + 0.3, start.y, start.yaw}};
  const Trace tr = run(ctl, car, kDt, 200);
  EXPECT_EQ(tr.final_status, ControlStatus::GoalReached);
  for (const auto& o : tr.outputs) {
    if (!is_stopped(o.status)) {
      EXPECT_GT(o.command.v, 0.0);
    }
  }
  EXPECT_LT(std::hypot(tr.poses.back().x, tr.poses.back().y), 0.15 + 1e-9);  // the taught start
}

TEST(Controller, StopsWithinGoalToleranceAndStaysStopped) {
  const ReferencePath path(make_trajectory(line(0, 0, 0.7, 15.0)));
  OrthogonalExponentialController ctl(path);
  Unicycle car{{0.0, 0.0, 0.7}};
  const Trace tr = run(ctl, car, kDt, 100);
  ASSERT_EQ(tr.final_status, ControlStatus::GoalReached);
  const double d = distance_to_end(path, tr.poses.back());
  EXPECT_LE(d, 0.15);
  EXPECT_GT(d, 0.15 - 0.5 * kDt - 1e-9);  // stops on the first update inside τ_g (v_min·dt = 2.5 cm)
  // Speed decays as exp(−K_g/d_g) on the approach: at d_g ≈ 1 m, v ≈ 1.5·e^−0.5 = 0.91 m/s.
  int checked = 0;
  for (const auto& o : tr.outputs)
    if (std::abs(o.diagnostics.d_g - 1.0) < 0.05) {
      EXPECT_NEAR(o.command.v, 1.5 * std::exp(-0.5 / o.diagnostics.d_g), 1e-9);
      ++checked;
    }
  EXPECT_GT(checked, 0);
  const ControlOutput again = ctl.update(tr.poses.back());
  EXPECT_EQ(again.status, ControlStatus::GoalReached);
  EXPECT_EQ(again.command.v, 0.0);
  EXPECT_EQ(again.command.omega, 0.0);
}

TEST(Controller, GoalPassedWhenTheEndIsMissedLaterally) {
  const ReferencePath path(make_trajectory(line(0, 0, 0, 10.0)));
  OrthogonalExponentialController ctl(path);
  Unicycle car{{9.3, 0.6, 0.0}};  // 0.6 m off, 0.7 m before the end: cannot converge within τ_g in time
  const Trace tr = run(ctl, car, kDt, 20);
  EXPECT_EQ(tr.final_status, ControlStatus::GoalPassed);
  EXPECT_GT(tr.poses.back().x, 10.0 - 1e-9);
  // Beyond the end but 2.5 m to the side (a replayed drive that ends elsewhere): not "the path is done" — the
  // safety stop, as anywhere farther than τ_w from the path.
  OrthogonalExponentialController far(path);
  const ControlOutput o = far.update(Pose2D{10.3, 2.5, 0.0});
  EXPECT_EQ(o.status, ControlStatus::SafetyStop);
}

TEST(Controller, SafetyStopWhenDisplacedBeyondTauW) {
  const ReferencePath path(make_trajectory(line(0, 0, 0, 40.0)));
  for (const double jump : {0.8, 1.2}) {
    SCOPED_TRACE("lateral jump " + std::to_string(jump));
    OrthogonalExponentialController ctl(path);
    Unicycle car{{0.0, 0.0, 0.0}};
    bool jumped = false;
    const Trace tr = run(ctl, car, kDt, 100, [&](double t, Unicycle& c) {
      if (!jumped && t >= 5.0) {
        c.pose.y += jump;  // a localization jump (or the robot pushed aside)
        jumped = true;
      }
    });
    if (jump > 1.0) {
      EXPECT_EQ(tr.final_status, ControlStatus::SafetyStop);
      EXPECT_NEAR(tr.time, 5.0, kDt + 1e-9);  // on the first update after the jump
      EXPECT_EQ(tr.outputs.back().command.v, 0.0);
      EXPECT_GT(tr.outputs.back().diagnostics.nearest_pose_distance, 1.0);
      EXPECT_EQ(ctl.update(tr.poses.back()).status, ControlStatus::SafetyStop);  // latched
      ctl.reset(tr.outputs.back().diagnostics.s);
      EXPECT_EQ(ctl.update(Pose2D{tr.poses.back().x, 0.1, 0.0}).status, ControlStatus::Following);
    } else {
      EXPECT_EQ(tr.final_status, ControlStatus::GoalReached);
    }
  }
}

TEST(Controller, TurnsInPlaceAtTheTurnaroundOfARoundTrip) {
  // Path C's round trip as the recorder splits it: out 10 m east, in-place turn, back 10 m west.
  ReferenceTrajectory t = make_trajectory(line(0, 0, 0, 10.0));
  append(t, make_trajectory(line(10, 0.0, kPi, 10.0), 1, 1, 10.0));
  const ReferencePath path(t);
  OrthogonalExponentialController ctl(path);
  Unicycle car{{0.0, 0.0, 0.0}};
  const Trace tr = run(ctl, car, kDt, 100);
  EXPECT_EQ(tr.final_status, ControlStatus::GoalReached);
  int turning = 0;
  double max_ct = 0;
  for (const auto& o : tr.outputs) {
    if (o.status == ControlStatus::TurningInPlace) {
      ++turning;
      EXPECT_EQ(o.command.v, 0.0);
      EXPECT_EQ(o.diagnostics.segment, 1u);
    }
    max_ct = std::max(max_ct, o.diagnostics.cross_track);
  }
  EXPECT_GT(turning, static_cast<int>((kPi - 0.5) / 1.0 / kDt));  // ≥ (π − 0.5) rad at ω_m
  EXPECT_LT(max_ct, 0.2);
  EXPECT_LT(distance_to_end(path, tr.poses.back()), 0.15 + 1e-9);
}

// A round trip that ends where it starts, the robot put down at the start facing the way the path comes back:
// the heading alone prefers the goal's pass (ending the repeat at once); a segment's first edge counts as
// agreeing (the robot turns in place there), so the repeat starts at the start and drives the whole path.
TEST(Controller, RoundTripStartedFacingBackTurnsInPlaceAndDrivesIt) {
  ReferenceTrajectory t = make_trajectory(line(0, 0, 0, 10.0));
  append(t, make_trajectory(line(10, 0.0, kPi, 10.0), 1, 1, 10.0));
  const ReferencePath path(t);
  OrthogonalExponentialController ctl(path);
  Unicycle car{{0.05, 0.0, kPi}};
  const Trace tr = run(ctl, car, kDt, 100);
  ASSERT_FALSE(tr.outputs.empty());
  EXPECT_EQ(tr.outputs.front().status, ControlStatus::TurningInPlace);
  EXPECT_EQ(tr.outputs.front().diagnostics.segment, 0u);
  EXPECT_LT(tr.outputs.front().diagnostics.s, 0.1);
  EXPECT_EQ(tr.final_status, ControlStatus::GoalReached);
  double x_max = 0;
  for (const auto& p : tr.poses) x_max = std::max(x_max, p.x);
  EXPECT_GT(x_max, 9.8);  // it drove out to the turnaround and back
}

// An in-place turn onto a segment that curves round at once (0.3 m straight, then a U-turn of radius 3 m and 3 m straight):
// while the robot turns on the spot its heading passes those of the curve ahead, and a heading-gated
// projection took the curve (up to 1 m in, measured). The controller turns the gate off while turning in
// place: the projection stays at the segment's start until the robot faces along it, then the robot drives
// the segment to the goal.
TEST(Controller, TurnInPlaceOntoACurveKeepsTheProjectionAtTheStart) {
  ReferenceTrajectory t = make_trajectory(line(0, 0, 0, 5.0));
  append(t, make_trajectory(concat(concat(line(5, 0, kPi, 0.3), arc(4.7, 0, kPi, 3.0, false, kPi * 3.0)),
                                   line(4.7, 6.0, 0.0, 3.0)),
                            1, 1, 5.0));
  const ReferencePath path(t);
  OrthogonalExponentialController ctl(path);
  Unicycle car{{0.0, 0.0, 0.0}};
  const Trace tr = run(ctl, car, kDt, 100);
  EXPECT_EQ(tr.final_status, ControlStatus::GoalReached);
  const double s1 = path.segments()[1].s_begin;
  int turning = 0;
  for (const auto& o : tr.outputs) {
    if (o.status != ControlStatus::TurningInPlace) continue;
    ++turning;
    EXPECT_LT(o.diagnostics.s - s1, 0.2) << "turning in place, projected " << o.diagnostics.s - s1 << " m in";
    EXPECT_LT(o.diagnostics.cross_track, 0.1);
  }
  EXPECT_GT(turning, static_cast<int>((kPi - 0.5) / 1.0 / kDt));
  EXPECT_LT(distance_to_end(path, tr.poses.back()), 0.15 + 1e-9);
}

TEST(Controller, ClosedLoopLapFinishesAtTheEndNotTheStart) {
  const double R = 8.0;
  const ReferencePath path(make_trajectory(arc(0, 0, 0, R, true, 2 * kPi * R)));
  OrthogonalExponentialController ctl(path);
  Unicycle car{{-0.05, 0.0, 0.0}};
  const Trace tr = run(ctl, car, kDt, 100);
  EXPECT_EQ(tr.final_status, ControlStatus::GoalReached);
  EXPECT_GT(tr.time, 2 * kPi * R / 1.5 * 0.9);
}

TEST(Controller, TeachThenRepeat) {
  WILN_SEEDED_RNG();
  // The whole loop in the plane: a teach with a reversal recorded at 10 Hz, then repeated from a 0.3 m
  // initialization error at 20 Hz — once without noise, once with ICP-like noise (1 cm, 3 mrad) on both the
  // teach and the repeat localization. Noise must not change the tracking much: the cross-track error is then
  // dominated by the law's steady offset in curves (κ = 0.15 and 0.125 here: 19 cm and 16 cm).
  std::normal_distribution<double> n(0, 0.01), ny(0, 0.003);
  auto teach = [&](bool noisy) {
    ReferencePathRecorder rec;
    double t = 0;
    Unicycle car({0, 0, 0});
    auto drive = [&](double v, double omega, double seconds) {
      for (double s = 0; s < seconds; s += 0.1, t += 0.1) {
        car.step({v, omega}, 0.1);
        const double e = noisy ? 1 : 0;
        rec.add(t, from_xyz_rpy(car.pose.x + e * n(rng), car.pose.y + e * n(rng), 0, 0, 0, car.pose.yaw + e * ny(rng)));
      }
    };
    drive(1.0, 0.0, 8);
    drive(1.0, 0.15, 10);
    drive(-0.8, 0.1, 8);
    return ReferencePath(rec.finish());
  };
  auto repeat = [&](const ReferencePath& path, bool noisy) {
    OrthogonalExponentialController ctl(path);
    Unicycle car({0.0, 0.3, 0.05});
    std::vector<double> ct;
    for (double time = 0; time < 200; time += kDt) {
      const double e = noisy ? 1 : 0;
      const ControlOutput o = ctl.update(Pose2D{car.pose.x + e * n(rng), car.pose.y + e * n(rng), car.pose.yaw + e * ny(rng)});
      if (is_stopped(o.status)) break;
      // Error of the true pose against the true (clean) path would need the clean path; the controller's own
      // cross-track (noisy pose against noisy path) is what the field report plots (Fig. 11).
      ct.push_back(o.diagnostics.cross_track);
      car.step(o.command, kDt);
    }
    EXPECT_EQ(ctl.status(), ControlStatus::GoalReached);
    return ct;
  };
  const ReferencePath clean_path = teach(false), noisy_path = teach(true);
  ASSERT_EQ(clean_path.segments().size(), 2u);
  ASSERT_EQ(noisy_path.segments().size(), 2u);
  const std::vector<double> clean = repeat(clean_path, false), noisy = repeat(noisy_path, true);
  EXPECT_LE(stats::max(clean), clean.front() + 1e-9);  // never worse than the initial error
  EXPECT_NEAR(stats::median(noisy), stats::median(clean), 0.02);
  EXPECT_NEAR(stats::percentile(noisy, 90), stats::percentile(clean, 90), 0.03);
  EXPECT_LT(stats::max(noisy), stats::max(clean) + 0.08);
}

TEST(Controller, RejectsNaNPosesAndBadParameters) {
  OrthogonalExponentialController ctl(ReferencePath(make_trajectory(line(0, 0, 0, 5.0))));
  EXPECT_THROW(ctl.update(Pose2D{std::nan(""), 0, 0}), Error);
  EXPECT_THROW(ctl.update(Pose2D{0, 0, std::numeric_limits<double>::infinity()}), Error);
  ControllerConfig c;
  c.v_min = 2.0;
  EXPECT_THROW(OrthogonalExponentialController(ReferencePath(make_trajectory(line(0, 0, 0, 5.0))), c), Error);
}

TEST(ControllerConfig, Table1DefaultsStrictKeysAndThePartFile) {
  const ControllerConfig d = read_controller_config(config::Section(YAML::Node(), "path_following"));
  EXPECT_EQ(d.k, 0.4);
  EXPECT_EQ(d.K_h, 3.0);
  EXPECT_EQ(d.omega_max, 1.0);
  EXPECT_EQ(d.K_g, 0.5);
  EXPECT_EQ(d.v_nom, 1.5);
  EXPECT_EQ(d.v_min, 0.5);
  EXPECT_EQ(d.v_max, 1.5);
  EXPECT_EQ(d.tau_g, 0.15);
  EXPECT_EQ(d.tau_w, 1.0);
  EXPECT_FALSE(d.curvature_speed);

  const auto root = config::load_string("path_following: {k: 0.3, K_h: 2.0, heading_from: positions}\n");
  const ControllerConfig c = read_controller_config(config::Section(root["path_following"], "path_following"));
  EXPECT_EQ(c.k, 0.3);
  EXPECT_EQ(c.K_h, 2.0);
  EXPECT_EQ(c.path.heading, HeadingSource::Positions);
  auto error = [](const std::string& yaml) {
    const auto r = config::load_string(yaml);
    try {
      read_controller_config(config::Section(r["path_following"], "path_following"));
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("path_following: {omega_mx: 3}\n").find("did you mean 'omega_max'"), std::string::npos);
  EXPECT_NE(error("path_following: {v_min: 2.0}\n").find("exceeds v_max"), std::string::npos);
  EXPECT_NE(error("path_following: {tau_g: -1}\n").find("out of range"), std::string::npos);

  const auto part = config::load_file((wiln::test::source_dir() / "config" / "wiln.yaml").string());
  const ControllerConfig f = read_controller_config(config::Section(part["path_following"], "path_following"));
  EXPECT_EQ(f.k, d.k);
  EXPECT_EQ(f.K_h, d.K_h);
  EXPECT_EQ(f.omega_max, d.omega_max);
  EXPECT_EQ(f.K_g, d.K_g);
  EXPECT_EQ(f.v_nom, d.v_nom);
  EXPECT_EQ(f.v_min, d.v_min);
  EXPECT_EQ(f.v_max, d.v_max);
  EXPECT_EQ(f.tau_g, d.tau_g);
  EXPECT_EQ(f.tau_w, d.tau_w);
  EXPECT_EQ(f.curvature_speed, d.curvature_speed);
  EXPECT_EQ(f.curvature_gain, d.curvature_gain);
  EXPECT_EQ(f.curvature_lookahead, d.curvature_lookahead);
  EXPECT_EQ(f.window_forward, d.window_forward);
  EXPECT_EQ(f.window_backward, d.window_backward);
  EXPECT_EQ(f.init_slack, d.init_slack);
  EXPECT_EQ(f.turn_in_place, d.turn_in_place);
  EXPECT_EQ(f.turn_in_place_enter, d.turn_in_place_enter);
  EXPECT_EQ(f.turn_in_place_exit, d.turn_in_place_exit);
  EXPECT_EQ(f.path.heading, d.path.heading);
  EXPECT_EQ(f.path.curvature_neighbours, d.path.curvature_neighbours);
}
