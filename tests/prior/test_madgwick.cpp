// Madgwick filter against analytic truth (issue 3, "Tests that must pass": Madgwick).
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

#include "prior_sim.hpp"
#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/prior/madgwick.hpp"
#include "wiln/prior/prior_integrator.hpp"

using namespace wiln;
using namespace wiln::prior;

namespace {
constexpr double kDeg = M_PI / 180.0;

// Runs a constant-rate rotation from attitude R0 for `duration` s at 100 Hz; returns the largest attitude
// error against the closed form q0·Exp(ω t).
double constant_rate_error(const Eigen::Vector3d& w, double gain, double duration = 10.0) {
  sim::Motion m;
  m.T0 = from_xyz_rpy(0, 0, 0, 10 * kDeg, -5 * kDeg, 0);
  m.w = w;
  MadgwickOptions o;
  o.gain = gain;
  MadgwickFilter f(o);
  f.initialize(Eigen::Quaterniond(m.T0.linear()), 0.0, w);
  double worst = 0;
  for (const auto& s : m.imu_stream(duration)) {
    if (s.t == 0) continue;
    EXPECT_NE(f.update(s), MadgwickFilter::Step::Rejected);
    worst = std::max(worst, sim::angle_between(f.orientation().toRotationMatrix(), m.pose(s.t).linear()));
  }
  return worst;
}
}  // namespace

TEST(Madgwick, ConstantRateAboutEachAxisAndCombinedMatchesClosedForm) {
  const std::vector<Eigen::Vector3d> rates = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.6, -0.8, 0.5}};
  for (const auto& w : rates) {
    SCOPED_TRACE("omega = " + std::to_string(w.x()) + " " + std::to_string(w.y()) + " " + std::to_string(w.z()));
    // Gyro alone (β = 0): exact integration of a constant rate, 10 s = up to 1.6 turns.
    const double e0 = constant_rate_error(w, 0.0);
    // Default β with a consistent accelerometer: the correction must not disturb an exact estimate.
    const double e1 = constant_rate_error(w, 0.1);
    std::cout << "[ measured ] constant rate: max attitude error beta=0: " << e0 << " rad, beta=0.1: " << e1 << " rad\n";
    EXPECT_LT(e0, 1e-9);
    EXPECT_LT(e1, 1e-6);
  }
}

TEST(Madgwick, NoisySensorsKeepTiltWithinBoundWhileRotating) {
  WILN_SEEDED_RNG();
  std::normal_distribution<double> gn(0.0, 0.005), an(0.0, 0.1);  // rad/s, m/s² (BorealTC-like static noise)
  sim::Motion m;
  m.w = {0.3, -0.2, 0.8};
  MadgwickFilter f;
  f.initialize(Eigen::Quaterniond(m.T0.linear()), 0.0, m.w);
  double worst_tilt = 0;
  for (auto s : m.imu_stream(60.0)) {
    if (s.t == 0) continue;
    s.gyro += Eigen::Vector3d(gn(rng), gn(rng), gn(rng));
    s.accel += Eigen::Vector3d(an(rng), an(rng), an(rng));
    f.update(s);
    // Tilt error: angle between estimated and true gravity directions (yaw is unobservable).
    const Eigen::Vector3d up_est = f.orientation().conjugate() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up_true = m.pose(s.t).linear().transpose() * Eigen::Vector3d::UnitZ();
    if (s.t > 1.0) worst_tilt = std::max(worst_tilt, std::acos(std::clamp(up_est.dot(up_true), -1.0, 1.0)));
  }
  std::cout << "[ measured ] noisy rotation 60 s: max tilt error " << worst_tilt / kDeg << " deg\n";
  // Measured 0.66–0.82° over 40 seeds (accelerometer noise alone tilts a single sample by ≈ 0.6°).
  EXPECT_LT(worst_tilt, 1.25 * kDeg);
}

TEST(Madgwick, RollPitchConvergeFromThirtyDegreesAtTwoBetaRadiansPerSecond) {
  // Truth: level and still. Start 30° wrong in roll, in pitch, and in both. The normalised gradient step turns
  // the estimate at ≈ 2β rad/s, so 29° takes ≈ 0.506 / (2β) s: 2.5 s at imu_filter_madgwick's β = 0.1,
  // 12.7 s at wiln's default 0.02. We require < 1° within 1.2× that time, and not much faster.
  const std::vector<Eigen::Vector2d> starts = {{30, 0}, {0, 30}, {-30, 0}, {21.2, -21.2}};
  for (const double gain : {0.1, MadgwickOptions{}.gain}) {
    const double expected = 0.506 / (2 * gain);
    for (const auto& rp : starts) {
      MadgwickOptions o;
      o.gain = gain;
      MadgwickFilter f(o);
      f.initialize(Eigen::Quaterniond(from_xyz_rpy(0, 0, 0, rp.x() * kDeg, rp.y() * kDeg, 0).linear()), 0.0);
      double converged = -1;
      for (int k = 1; k <= static_cast<int>(200 * expected); ++k) {
        ImuSample s;
        s.t = k * 0.01;
        s.accel = {0, 0, 9.80665};
        f.update(s);
        const Eigen::Vector3d rpy = rpy_of(f.orientation().toRotationMatrix());
        const double err = std::hypot(rpy.x(), rpy.y());
        if (err < 1 * kDeg && converged < 0) converged = s.t;
        if (err >= 1 * kDeg) converged = -1;  // must stay converged
      }
      std::cout << "[ measured ] convergence from roll " << rp.x() << " pitch " << rp.y() << " deg: " << converged
                << " s to < 1 deg (beta " << gain << ")\n";
      EXPECT_GT(converged, 0.0);
      EXPECT_LT(converged, 1.2 * expected);
      EXPECT_GT(converged, 0.6 * expected);  // a much faster convergence would mean β is not what it says
    }
  }
}

TEST(Madgwick, InitialisesFromGravityAndEstimatesBiasOnAStationaryStart) {
  WILN_SEEDED_RNG();
  std::normal_distribution<double> gn(0.0, 0.003), an(0.0, 0.05);
  const Eigen::Vector3d bias(0.004, -0.003, 0.01);  // rad/s
  const Eigen::Matrix3d R = from_xyz_rpy(0, 0, 0, 4 * kDeg, -7 * kDeg, 0).linear();
  auto sample = [&](double t) {
    ImuSample s;
    s.t = t;
    s.gyro = bias + Eigen::Vector3d(gn(rng), gn(rng), gn(rng));
    s.accel = R.transpose() * Eigen::Vector3d(0, 0, 9.80665) + Eigen::Vector3d(an(rng), an(rng), an(rng));
    return s;
  };
  std::vector<ImuSample> window;
  for (int k = 0; k < 100; ++k) window.push_back(sample(k * 0.01));
  for (bool estimate : {true, false}) {
    MadgwickOptions o;
    o.estimate_gyro_bias = estimate;
    MadgwickFilter f(o);
    EXPECT_TRUE(f.initialize(window));
    const Eigen::Vector3d rpy0 = rpy_of(f.orientation().toRotationMatrix());
    EXPECT_NEAR(rpy0.x(), 4 * kDeg, 0.1 * kDeg);
    EXPECT_NEAR(rpy0.y(), -7 * kDeg, 0.1 * kDeg);
    EXPECT_NEAR(rpy0.z(), 0.0, 1e-12);
    if (estimate) {
      // Mean of 100 samples of σ = 0.003 rad/s noise: σ/√100 = 3e-4 per axis; 5σ over three axes.
      EXPECT_LT((f.gyro_bias() - bias).norm(), 1.5e-3);
    }
    for (int k = 100; k < 6100; ++k) f.update(sample(k * 0.01));
    const double yaw = rpy_of(f.orientation().toRotationMatrix()).z();
    std::cout << "[ measured ] 60 s stationary, bias (0.004,-0.003,0.01) rad/s, estimate_gyro_bias=" << estimate
              << ": yaw drift " << yaw / kDeg << " deg\n";
    if (estimate) {
      // The residual bias (σ 3e-4 rad/s, see above) integrates to σ ≈ 1.0° over 60 s: 4σ.
      EXPECT_LT(std::abs(yaw), 4.2 * kDeg);
    } else {
      EXPECT_GT(std::abs(yaw), 25.0 * kDeg);  // 0.01 rad/s for 60 s = 34°: the bias really is there
    }
  }
}

TEST(Madgwick, ABiasBeyondTheStationaryThresholdIsStillEstimated) {
  // A cheap gyro biased 0.03 rad/s (1.7°/s) about z, still: the RMS of ‖ω‖ (0.03) exceeds stationary_gyro
  // (0.02), so the window used to be judged "moving" and the bias never estimated (1.7°/s of yaw drift). Its
  // spread about the mean is only the noise: still, bias estimated. A window turning at 0.2 rad/s is not still.
  WILN_SEEDED_RNG();
  std::normal_distribution<double> gn(0.0, 0.003);
  for (const double rate : {0.03, 0.2}) {
    std::vector<ImuSample> window;
    for (int k = 0; k < 50; ++k) {
      ImuSample s;
      s.t = k * 0.01;
      s.gyro = Eigen::Vector3d(gn(rng), gn(rng), rate + gn(rng));
      s.accel = Eigen::Vector3d(0, 0, 9.80665);
      window.push_back(s);
    }
    MadgwickFilter f{MadgwickOptions{}};
    const bool still = f.initialize(window);
    if (rate < 0.1) {
      EXPECT_TRUE(still);
      EXPECT_NEAR(f.gyro_bias().z(), rate, 2e-3);
    } else {
      EXPECT_FALSE(still) << "a turn at " << rate << " rad/s is not a bias";
      EXPECT_EQ(f.gyro_bias().norm(), 0.0);
    }
  }
}

TEST(Madgwick, AnAccelerometerInGIsRefusedAndAWarmUpWindowRetried) {
  // An IMU that reports in g (≈ 1 at rest): refused at initialisation with a message about units (before, it
  // passed, and every later sample was skipped as "not 1 g": a gyro-only attitude).
  std::vector<ImuSample> in_g;
  for (int k = 0; k < 20; ++k) {
    ImuSample s;
    s.t = k * 0.01;
    s.accel = Eigen::Vector3d(0, 0, 1.0);
    in_g.push_back(s);
  }
  MadgwickFilter f{MadgwickOptions{}};
  try {
    f.initialize(in_g);
    ADD_FAILURE() << "an accelerometer in g was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("must report m/s^2"), std::string::npos) << e.what();
  }
  // Through the prior: a driver's warm-up (20 samples of zero acceleration) does not end the run; the next good
  // window initialises it.
  Warnings counted([](const std::string&) {});
  PriorIntegrator integ(IntegratorOptions{}, &counted);
  for (int k = 0; k < 60; ++k) {
    ImuSample s;
    s.t = k * 0.01;
    s.accel = k < 20 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(0, 0, 9.80665);
    EXPECT_NO_THROW(integ.add_imu(s)) << k;
  }
  EXPECT_EQ(counted.count("imu_init_rejected"), 1);
  EXPECT_TRUE(integ.filter().initialized());
  EXPECT_TRUE(integ.trajectory().covers(0.5));
  EXPECT_FALSE(integ.trajectory().covers(0.1));
}

TEST(Madgwick, AccelerationFarFromOneGSkipsTheCorrection) {
  // A 0.2 s impact of 3 g sideways while still and level. Skipped: the attitude does not move. Not
  // skipped (rejection disabled): the normalised gradient pulls ≈ 2β·0.2 s ≈ 2.3° toward the wrong "down".
  for (bool reject : {true, false}) {
    MadgwickOptions o;
    o.gain = 0.1;  // the 2.3° below is at imu_filter_madgwick's β
    o.accel_rejection = reject ? 0.25 : 100.0;
    MadgwickFilter f(o);
    f.initialize(Eigen::Quaterniond::Identity(), 0.0);
    for (int k = 1; k <= 100; ++k) {
      ImuSample s;
      s.t = k * 0.01;
      s.accel = (k > 50 && k <= 70) ? Eigen::Vector3d(0, 29.4, 9.80665) : Eigen::Vector3d(0, 0, 9.80665);
      f.update(s);
      if (k == 70) {
        const double tilt = rotation_angle(f.orientation().toRotationMatrix());
        std::cout << "[ measured ] after 0.2 s of 3 g, reject=" << reject << ": tilt " << tilt / kDeg << " deg\n";
        if (reject) {
          EXPECT_LT(tilt, 1e-9);
          EXPECT_EQ(f.stats().accel_skipped, 20);
        } else {
          EXPECT_GT(tilt, 1.5 * kDeg);
        }
      }
    }
  }
}

TEST(Madgwick, GapsAreIntegratedAndCountedOutOfOrderAndNonFiniteRejected) {
  std::vector<std::string> printed;
  Warnings w([&](const std::string& m) { printed.push_back(m); });
  MadgwickFilter f({}, &w);
  sim::Motion m;
  m.w = {0, 0, 0.5};
  f.initialize(Eigen::Quaterniond::Identity(), 0.0, m.w);
  for (int k = 1; k <= 100; ++k) f.update(m.imu(k * 0.01));
  // 1-second gap: constant rate, so integrating across it is exact; it is counted and reported.
  EXPECT_EQ(f.update(m.imu(2.0)), MadgwickFilter::Step::Corrected);
  EXPECT_EQ(f.stats().gaps, 1);
  EXPECT_NEAR(f.stats().longest_gap, 1.0, 1e-12);
  EXPECT_LT(sim::angle_between(f.orientation().toRotationMatrix(), m.pose(2.0).linear()), 1e-9);
  // Duplicate, earlier, NaN, inf: rejected, counted, attitude untouched.
  const Eigen::Quaterniond before = f.orientation();
  EXPECT_EQ(f.update(m.imu(2.0)), MadgwickFilter::Step::Rejected);
  EXPECT_EQ(f.update(m.imu(1.5)), MadgwickFilter::Step::Rejected);
  ImuSample bad = m.imu(2.01);
  bad.gyro.x() = std::nan("");
  EXPECT_EQ(f.update(bad), MadgwickFilter::Step::Rejected);
  bad = m.imu(2.01);
  bad.accel.z() = INFINITY;
  EXPECT_EQ(f.update(bad), MadgwickFilter::Step::Rejected);
  EXPECT_EQ(f.stats().rejected_out_of_order, 2);
  EXPECT_EQ(f.stats().rejected_non_finite, 2);
  EXPECT_TRUE(f.orientation().coeffs().isApprox(before.coeffs(), 0));
  EXPECT_EQ(f.update(m.imu(2.01)), MadgwickFilter::Step::Corrected);
  EXPECT_TRUE(f.orientation().coeffs().allFinite());
  // Each kind printed once, with its count kept.
  EXPECT_EQ(w.count("imu_out_of_order"), 2);
  EXPECT_EQ(w.count("imu_non_finite"), 2);
  EXPECT_EQ(w.count("imu_gap"), 1);
  ASSERT_EQ(printed.size(), 3u);
  EXPECT_NE(printed[0].find("gap of 1.000 s"), std::string::npos) << printed[0];
}
