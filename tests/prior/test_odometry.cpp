// Wheel odometry integrated with the IMU attitude against closed-form motion (issue 3: "Odometry: straight
// line, pure rotation, arc, and a slope (pitch ≠ 0) integrate to the analytic pose").
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "prior_sim.hpp"
#include "wiln/prior/offline.hpp"
#include "wiln/prior/wheel_odometry.hpp"

using namespace wiln;
using namespace wiln::prior;

namespace {
constexpr double kDeg = M_PI / 180.0;

struct Errors {
  double translation = 0, rotation = 0;
};

// 100 Hz IMU and 10 Hz wheels (or body velocities) from `m` for `duration` s through run_prior; the
// largest pose error over every emitted pose.
Errors run(const sim::Motion& m, double duration, bool body_velocity = false, IntegratorOptions o = {}) {
  WheelData wheels;
  for (int k = 0; k <= static_cast<int>(duration * 10); ++k) {
    const double t = m.t0 + k * 0.1;
    if (body_velocity)
      wheels.body.push_back({t, m.v, m.w.z()});
    else
      wheels.wheels.push_back(m.wheels(t, o.odometry.track_width));
  }
  Warnings quiet([](const std::string&) {});
  const PriorIntegrator integ = run_prior(m.imu_stream(duration), wheels, o, &quiet);
  EXPECT_EQ(integ.trajectory().size(), static_cast<std::size_t>(std::lround(duration * 100)) + 1);
  Errors e;
  for (const auto& p : integ.trajectory().poses()) {
    const PoseError pe = pose_error(p.isometry(), m.pose(p.t));
    e.translation = std::max(e.translation, pe.translation);
    e.rotation = std::max(e.rotation, pe.rotation);
  }
  return e;
}
}  // namespace

TEST(SkidSteer, BodyVelocitiesFromWheelSpeeds) {
  SkidSteerOptions o;
  o.track_width = 0.8;
  o.scale = 0.63;
  const BodyVelocity b = skid_steer({1.0, 0.6, 1.4}, o);
  EXPECT_DOUBLE_EQ(b.t, 1.0);
  EXPECT_DOUBLE_EQ(b.linear.x(), 0.63 * 1.0);
  EXPECT_DOUBLE_EQ(b.linear.y(), 0.0);
  EXPECT_DOUBLE_EQ(b.yaw_rate, 0.8 / 0.8);
}

TEST(Odometry, StraightLine) {
  sim::Motion m;
  m.v = {1.0, 0, 0};
  const Errors e = run(m, 10.0);
  std::cout << "[ measured ] straight 10 m: max error " << e.translation << " m, " << e.rotation << " rad\n";
  EXPECT_LT(e.translation, 1e-9);
  EXPECT_LT(e.rotation, 1e-9);
}

TEST(Odometry, ScaleFactorShortensTheDistance) {
  // Tracks slipping on snow: the wheels report 1 m/s, the robot makes 0.63 m/s (ALGORITHMS.md §9).
  sim::Motion wheels_say;
  wheels_say.v = {1.0, 0, 0};
  WheelData w;
  for (int k = 0; k <= 100; ++k) w.wheels.push_back(wheels_say.wheels(k * 0.1, 1.0));
  IntegratorOptions o;
  o.odometry.scale = 0.63;
  const PriorIntegrator integ = run_prior(wheels_say.imu_stream(10.0), w, o);
  EXPECT_NEAR(integ.trajectory().at(10.0).translation().x(), 6.3, 1e-9);
}

TEST(Odometry, ScaleFactorAppliesToABodyVelocityTwistToo) {
  // nav_msgs/Odometry from a base controller is wheel speed as well: odometry.scale must not be ignored there.
  sim::Motion twist_says;
  twist_says.v = {1.0, 0, 0};
  WheelData w;
  for (int k = 0; k <= 100; ++k) w.body.push_back({k * 0.1, twist_says.v, 0.0});
  IntegratorOptions o;
  o.odometry.scale = 0.63;
  const PriorIntegrator integ = run_prior(twist_says.imu_stream(10.0), w, o);
  EXPECT_NEAR(integ.trajectory().at(10.0).translation().x(), 6.3, 1e-9);
}

// One message stamped 100 s in the future (a driver's glitch) must not stop the stream: before, every correct
// sample after it was "out of order" — the IMU prior ended there, and the glitch's wheel speed was held for 100 s.
TEST(Odometry, AMessageStampedInTheFutureIsDroppedAndARealGapIsKept) {
  sim::Motion still;  // at rest, facing +x
  Warnings counted([](const std::string&) {});
  PriorIntegrator integ(IntegratorOptions{}, &counted);
  auto imu = still.imu_stream(10.0);
  for (const auto& s : imu) {
    if (s.t > 3.0 && s.t < 3.011) {  // the glitches, once each: an IMU sample and a wheel sample at +100 s
      ImuSample g = s;
      g.t += 100.0;
      integ.add_imu(g);
      integ.add_body_velocity({s.t + 100.0, Eigen::Vector3d(1.0, 0, 0), 0.0});
    }
    integ.add_imu(s);
    if (std::lround(s.t * 100) % 5 == 0) integ.add_body_velocity({s.t, Eigen::Vector3d::Zero(), 0.0});
  }
  EXPECT_NEAR(integ.trajectory().end_time(), 10.0, 1e-9);  // the IMU went on to the end
  EXPECT_LT(integ.trajectory().at(10.0).translation().norm(), 1e-9);  // and the robot never moved
  EXPECT_EQ(counted.count("imu_time_glitch"), 1);
  EXPECT_EQ(counted.count("wheel_time_glitch"), 1);
  EXPECT_EQ(counted.count("imu_out_of_order"), 0);
  // A real 2 s gap: the sample after it continues from it, so it is kept (and the gap is a gap).
  PriorIntegrator gap(IntegratorOptions{}, &counted);
  for (const auto& s : imu)
    if (s.t < 4.0 || s.t > 6.0) gap.add_imu(s);
  EXPECT_NEAR(gap.trajectory().end_time(), 10.0, 1e-9);
  EXPECT_FALSE(gap.trajectory().covers(5.0));
  EXPECT_EQ(counted.count("imu_time_glitch"), 1);  // (no new one)
  // Two real gaps in a row (2 s each) with one sample between them: that sample cannot be told from a glitch
  // (nothing continues from it) and is dropped; the stream goes on after the second gap.
  PriorIntegrator two(IntegratorOptions{}, &counted);
  for (const auto& s : imu)
    if (s.t < 4.0 || std::abs(s.t - 6.0) < 1e-9 || s.t >= 8.0) two.add_imu(s);
  EXPECT_NEAR(two.trajectory().end_time(), 10.0, 1e-9);
  EXPECT_TRUE(two.trajectory().covers(9.0));
  EXPECT_EQ(counted.count("imu_time_glitch"), 2);
  // Two far-future stamps in a row (+100 s, then +200 s): both are glitches, and the stream goes on (a rule that
  // took the second as "continuing" the first would have accepted +100 s, and every correct sample after it would
  // be out of order: the prior stopped for good).
  Warnings pair([](const std::string&) {});
  PriorIntegrator twice(IntegratorOptions{}, &pair);
  for (const auto& s : imu) {
    if (std::abs(s.t - 3.0) < 1e-9)
      for (double ahead : {100.0, 200.0}) {
        ImuSample g = s;
        g.t += ahead;
        twice.add_imu(g);
      }
    twice.add_imu(s);
  }
  EXPECT_NEAR(twice.trajectory().end_time(), 10.0, 1e-9);
  EXPECT_EQ(pair.count("imu_time_glitch"), 2);
  EXPECT_EQ(pair.count("imu_out_of_order"), 0);
  // A stream ending on a held sample (a jump, nothing after it): dropped and said, not integrated over the jump.
  PriorIntegrator last(IntegratorOptions{}, &pair);
  for (const auto& s : imu) last.add_imu(s);
  ImuSample end = imu.back();
  end.t += 50.0;
  last.add_imu(end);
  last.finish();
  EXPECT_NEAR(last.trajectory().end_time(), 10.0, 1e-9);
  EXPECT_EQ(pair.count("imu_last_held"), 1);
  // The first samples on another clock (+100 s), before the initialisation window is full: one alone (nothing
  // to judge it against), or three continuing from each other (the correct samples after them form a run). The
  // window starts again from the correct samples instead of rejecting them all.
  for (const std::size_t ahead : {std::size_t{1}, std::size_t{3}}) {
    SCOPED_TRACE(std::to_string(ahead) + " mis-stamped first sample(s)");
    Warnings first([](const std::string&) {});
    PriorIntegrator early(IntegratorOptions{}, &first);
    for (std::size_t k = 0; k < ahead; ++k) {
      ImuSample g = imu[k];
      g.t += 100.0;
      early.add_imu(g);
    }
    for (const auto& s : imu) early.add_imu(s);
    EXPECT_TRUE(early.filter().initialized());
    EXPECT_NEAR(early.trajectory().end_time(), 10.0, 1e-9);
    EXPECT_EQ(first.count("imu_time_glitch"), 1);
  }
  // A sample stamped far in the past once the window holds good samples: rejected, the window kept (only a
  // lone first sample, or a run of three, restarts it).
  Warnings later([](const std::string&) {});
  PriorIntegrator kept(IntegratorOptions{}, &later);
  for (std::size_t i = 0; i < imu.size(); ++i) {
    kept.add_imu(imu[i]);
    if (i == 5) {
      ImuSample past = imu[i];
      past.t -= 50.0;
      kept.add_imu(past);
    }
  }
  EXPECT_EQ(later.count("imu_time_glitch"), 0);
  EXPECT_EQ(later.count("imu_out_of_order"), 1);
  EXPECT_NEAR(kept.trajectory().start_time(), imu.front().t, 1e-9);
}

TEST(Odometry, ASlowTurnAtStartIsNotTakenForAGyroBiasWhenTheWheelsSeeIt) {
  // Turning on the spot at 0.03 rad/s while the attitude initialises: the gyro alone cannot tell that from a bias
  // (it is below max_gyro_bias), the wheels can (their yaw rate) — then nothing is taken as bias.
  sim::Motion turning;
  turning.w = {0, 0, 0.03};
  WheelData w;
  for (int k = 0; k <= 20; ++k) w.wheels.push_back(turning.wheels(k * 0.1, 1.0));
  const PriorIntegrator with_wheels = run_prior(turning.imu_stream(2.0), w, IntegratorOptions{});
  EXPECT_FALSE(with_wheels.stationary_start());
  EXPECT_EQ(with_wheels.filter().gyro_bias().norm(), 0.0);
  // At rest, noisy encoders read ±0.04 rad/s in single samples (above the 0.02 rad/s a mean must exceed): their
  // mean says "at rest", and the bias is estimated.
  sim::Motion still;
  WheelData noisy;
  for (int k = 0; k <= 20; ++k) {
    const double e = (k % 2 ? 1 : -1) * 0.02;  // m/s per track: yaw rate ±0.04 rad/s on a 1 m track
    noisy.wheels.push_back(WheelSample{k * 0.1, -e, e});
  }
  EXPECT_TRUE(run_prior(still.imu_stream(2.0), noisy, IntegratorOptions{}).stationary_start());
  const PriorIntegrator imu_only = run_prior(turning.imu_stream(2.0), WheelData{}, IntegratorOptions{});
  EXPECT_TRUE(imu_only.stationary_start());  // the documented limit without wheels: taken as a bias
  EXPECT_NEAR(imu_only.filter().gyro_bias().z(), 0.03, 1e-6);
}

TEST(Odometry, PureRotationStaysInPlace) {
  sim::Motion m;
  m.w = {0, 0, 1.0};
  const Errors e = run(m, 10.0);
  std::cout << "[ measured ] pure rotation 10 rad: max error " << e.translation << " m, " << e.rotation << " rad\n";
  EXPECT_LT(e.translation, 1e-12);
  EXPECT_LT(e.rotation, 1e-9);
}

TEST(Odometry, ArcAtOneMetrePerSecondAndOneRadianPerSecond) {
  sim::Motion m;
  m.v = {1.0, 0, 0};
  m.w = {0, 0, 1.0};
  for (bool body : {false, true}) {
    const Errors e = run(m, 10.0, body);
    std::cout << "[ measured ] arc r=1 m, 10 s (" << (body ? "body velocities" : "wheels")
              << "): max error " << e.translation << " m, " << e.rotation << " rad\n";
    // Mid-step attitude on a chord: error per step v·dt·(ω dt)²/24 ≈ 4e-8 m, 1000 steps.
    EXPECT_LT(e.translation, 1e-4);
    EXPECT_LT(e.rotation, 1e-9);
  }
}

TEST(Odometry, SlopeGivesHeightAndArcOnASlope) {
  for (double w : {0.0, 0.5}) {
    sim::Motion m;
    m.T0 = from_xyz_rpy(0, 0, 0, 0, -10 * kDeg, 0);  // nose up 10° (R = Rz·Ry·Rx)
    m.v = {1.0, 0, 0};
    m.w = {0, 0, w};
    const Errors e = run(m, 10.0);
    std::cout << "[ measured ] 10 deg slope, yaw rate " << w << ": max error " << e.translation << " m, " << e.rotation
              << " rad; truth z(10 s) = " << m.pose(10.0).translation().z() << " m\n";
    EXPECT_LT(e.translation, 1e-4);
    EXPECT_LT(e.rotation, 1e-6);
  }
  // Sanity of the truth itself: straight up a 10° slope for 10 s at 1 m/s climbs 10·sin 10°.
  sim::Motion m;
  m.T0 = from_xyz_rpy(0, 0, 0, 0, -10 * kDeg, 0);
  m.v = {1.0, 0, 0};
  EXPECT_NEAR(m.pose(10.0).translation().z(), 10 * std::sin(10 * kDeg), 1e-12);
}

TEST(Odometry, MountedImuWithLeverArmAndCentripetalCompensation) {
  // IMU 0.3 m left, 0.5 m up, rotated like robot_localization's Husky (rpy −π/2, 0, π/2), turning.
  sim::Motion m;
  m.v = {1.0, 0, 0};
  m.w = {0, 0, 1.0};
  m.robot_to_imu = from_xyz_rpy(0, -0.3, 0.52, -M_PI / 2, 0, M_PI / 2);
  IntegratorOptions o;
  o.robot_to_imu = m.robot_to_imu;
  const Errors e = run(m, 10.0, false, o);
  std::cout << "[ measured ] mounted IMU, arc: max error " << e.translation << " m, " << e.rotation << " rad\n";
  EXPECT_LT(e.translation, 1e-4);
  EXPECT_LT(e.rotation, 1e-6);
  // Without compensation the 1 m/s² centripetal term reads as a roll of up to atan(1/9.8) = 5.8°.
  o.compensate_centripetal = false;
  const Errors u = run(m, 10.0, false, o);
  std::cout << "[ measured ] same without centripetal compensation: " << u.rotation / kDeg << " deg\n";
  EXPECT_GT(u.rotation, 3 * kDeg);
}

TEST(Odometry, LinearAccelerationCompensationKeepsPitchLevel) {
  // Flat ground, at rest for 1 s (the initialisation window), then 0.5 m/s² for 3 s up to 1.5 m/s, then
  // cruising; IMU at 100 Hz reads the specific force (a, 0, g); wheels at the Warthog's 4 Hz.
  const double g = 9.80665;
  auto accel_at = [](double t) { return t >= 1.0 && t < 4.0 ? 0.5 : 0.0; };
  auto speed_at = [](double t) { return t < 1.0 ? 0.0 : (t < 4.0 ? 0.5 * (t - 1.0) : 1.5); };
  std::vector<ImuSample> imu;
  for (int k = 0; k <= 800; ++k) {
    const double t = k * 0.01;
    imu.push_back({t, Eigen::Vector3d::Zero(), Eigen::Vector3d(accel_at(t), 0, g)});
  }
  WheelData wheels;
  for (int k = 0; k <= 32; ++k) wheels.wheels.push_back({k * 0.25, speed_at(k * 0.25), speed_at(k * 0.25)});
  struct Tilt {
    double mean = 0;    // over the acceleration and the wheel interval after it, t ∈ [1, 4.25]
    double steady = 0;  // largest once dv/dt is known, t ∈ [1.5, 4] (after the onset's wheel interval)
  };
  auto tilt = [&](bool compensate) {
    IntegratorOptions o;
    o.compensate_linear_acceleration = compensate;
    Warnings quiet([](const std::string&) {});
    const PriorIntegrator integ = run_prior(imu, wheels, o, &quiet);
    Tilt r;
    int n = 0;
    for (const auto& p : integ.trajectory().poses()) {
      const Eigen::Vector3d z = p.isometry().rotation().col(2);  // the robot's up axis in the world
      const double e = std::acos(std::clamp(z.z(), -1.0, 1.0));
      if (p.t >= 1.0 && p.t <= 4.25) {
        r.mean += e;
        ++n;
      }
      if (p.t >= 1.5 && p.t <= 4.0) r.steady = std::max(r.steady, e);
    }
    r.mean /= n;
    return r;
  };
  const Tilt with = tilt(true), without = tilt(false);
  std::cout << "[ measured ] 0.5 m/s² for 3 s: mean tilt error " << with.mean / kDeg << " deg compensated, "
            << without.mean / kDeg << " deg without; after the onset " << with.steady / kDeg << " vs "
            << without.steady / kDeg << " deg\n";
  // Without it the filter settles at atan(0.5 / g) = 2.9° while accelerating. With it, only the wheel interval
  // after the acceleration starts and stops (dv/dt is a backward difference of 4 Hz speeds) disturbs it.
  EXPECT_GT(without.steady, 2.5 * kDeg);
  EXPECT_LT(with.steady, 0.2 * kDeg);
  EXPECT_LT(with.mean, without.mean / 3);
}

// The wheel stream may start a little after the IMU's (the simulator's and a real robot's do): no warning for
// that, but one when it is still missing after the wheel timeout; the prior holds its position meanwhile.
TEST(Odometry, LateWheelStartWarnsOnlyPastTheTimeout) {
  for (const double first_wheel : {0.05, 0.4, 2.0}) {
    SCOPED_TRACE("first wheel sample at " + std::to_string(first_wheel) + " s");
    std::vector<std::string> messages;
    Warnings w([&](const std::string& m) { messages.push_back(m); });
    PriorIntegrator integ({}, &w);
    bool wheels_started = false;
    for (int k = 0; k <= 300; ++k) {  // 3 s at 100 Hz, at rest
      const double t = 0.01 * k;
      if (!wheels_started && t >= first_wheel) {
        integ.add_wheels({t, 0.0, 0.0});
        wheels_started = true;
      } else if (wheels_started && k % 10 == 0) {
        integ.add_wheels({t, 0.0, 0.0});
      }
      integ.add_imu({t, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.80665)});
    }
    const bool late = first_wheel > IntegratorOptions{}.wheel_timeout;
    EXPECT_EQ(w.count("wheel_missing") > 0, late);
    EXPECT_EQ(messages.size(), late ? 1u : 0u) << (messages.empty() ? "" : messages[0]);
    if (late) {
      EXPECT_NE(messages[0].find("no wheel odometry"), std::string::npos) << messages[0];
    }
    // Poses integrated without a wheel sample are counted either way (the first 0.2 s are the attitude's
    // initialisation window, integrated when it is full).
    if (first_wheel > 0.2) {
      EXPECT_GT(integ.stale_wheel_steps(), 0);
    } else {
      EXPECT_EQ(integ.stale_wheel_steps(), 0);
    }
    EXPECT_LT(integ.trajectory().poses().back().isometry().translation().norm(), 1e-9);
  }
}

// A warning that recurs on every step makes its message once: the counted occurrences do not format it again.
TEST(Warnings, LazyMessageIsMadeOnlyWhenPrinted) {
  std::vector<std::string> printed;
  Warnings w([&](const std::string& m) { printed.push_back(m); });
  int made = 0;
  for (int k = 0; k < 100; ++k) w.warn("stale", [&] { return "stale " + std::to_string(++made); });
  EXPECT_EQ(made, 1);
  EXPECT_EQ(w.count("stale"), 100);
  ASSERT_EQ(printed.size(), 1u);
  EXPECT_EQ(printed[0].rfind("stale 1 (further 'stale' warnings", 0), 0u) << printed[0];
}
