// The `prior:` configuration: config/wiln.yaml documents the built-in defaults (they must agree), and
// every key is checked.
#include <gtest/gtest.h>

#include "test_support.hpp"
#include "wiln/core/error.hpp"
#include "wiln/prior/prior_config.hpp"

using namespace wiln;
using namespace wiln::prior;

TEST(PriorConfig, ShippedFileEqualsTheBuiltInDefaults) {
  const PriorConfig file = load_prior_config((test::source_dir() / "config" / "wiln.yaml").string());
  const PriorConfig def = read_prior_config(config::Section(YAML::Node(), "prior"));
  const auto& a = file.integrator;
  const auto& b = def.integrator;
  EXPECT_EQ(a.madgwick.gain, b.madgwick.gain);
  EXPECT_EQ(a.madgwick.gravity, b.madgwick.gravity);
  EXPECT_EQ(a.madgwick.accel_rejection, b.madgwick.accel_rejection);
  EXPECT_EQ(a.madgwick.max_dt, b.madgwick.max_dt);
  EXPECT_EQ(a.madgwick.init_samples, b.madgwick.init_samples);
  EXPECT_EQ(a.madgwick.estimate_gyro_bias, b.madgwick.estimate_gyro_bias);
  EXPECT_EQ(a.madgwick.stationary_gyro, b.madgwick.stationary_gyro);
  EXPECT_EQ(a.madgwick.stationary_accel, b.madgwick.stationary_accel);
  EXPECT_EQ(a.compensate_centripetal, b.compensate_centripetal);
  EXPECT_EQ(a.compensate_linear_acceleration, b.compensate_linear_acceleration);
  EXPECT_EQ(a.odometry.track_width, b.odometry.track_width);
  EXPECT_EQ(a.odometry.scale, b.odometry.scale);
  EXPECT_EQ(a.wheel_timeout, b.wheel_timeout);
  EXPECT_TRUE(a.robot_to_imu.isApprox(b.robot_to_imu));
  EXPECT_TRUE(file.robot_to_lidar.isApprox(def.robot_to_lidar));
  EXPECT_EQ(a.trajectory.extrapolation, b.trajectory.extrapolation);
  EXPECT_EQ(a.trajectory.max_extrapolation, b.trajectory.max_extrapolation);
  EXPECT_EQ(a.trajectory.max_gap, b.trajectory.max_gap);
  EXPECT_EQ(a.trajectory.max_duration, b.trajectory.max_duration);
  EXPECT_EQ(file.deskew.enabled, def.deskew.enabled);
  EXPECT_EQ(file.deskew.reference, def.deskew.reference);
  EXPECT_EQ(file.deskew.times.unit, def.deskew.times.unit);
  EXPECT_EQ(file.deskew.times.max_sweep, def.deskew.times.max_sweep);
  EXPECT_EQ(file.deskew.grid_step, def.deskew.grid_step);
}

TEST(PriorConfig, ValuesAreReadAndBadKeysRejected) {
  const auto root = config::load_string(
      "prior:\n  madgwick: {gain: 0.033}\n  odometry: {track_width: 0.555, scale: 0.63}\n"
      "  extrinsics: {robot_to_lidar: [0.1, 0, 0.7, 0, 0, 3.14159]}\n  trajectory: {extrapolation: hold}\n"
      "  deskew: {reference: end, time_unit: nanoseconds}\n");
  const PriorConfig c = read_prior_config(config::Section(root["prior"], "prior"));
  EXPECT_DOUBLE_EQ(c.integrator.madgwick.gain, 0.033);
  EXPECT_DOUBLE_EQ(c.integrator.odometry.scale, 0.63);
  EXPECT_NEAR(c.robot_to_lidar.translation().z(), 0.7, 1e-12);
  EXPECT_EQ(c.integrator.trajectory.extrapolation, Extrapolation::Hold);
  EXPECT_EQ(c.deskew.reference, DeskewReference::End);
  EXPECT_EQ(c.deskew.times.unit, TimeUnit::Nanoseconds);
  auto bad = [](const std::string& yaml) {
    const auto r = config::load_string(yaml);
    try {
      read_prior_config(config::Section(r["prior"], "prior"));
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(bad("prior:\n  madgwick: {gian: 0.1}\n").find("prior.madgwick.gian"), std::string::npos);
  EXPECT_NE(bad("prior:\n  madgwick: {gain: -1}\n").find("out of range"), std::string::npos);
  EXPECT_NE(bad("prior:\n  deskew: {reference: middle}\n").find("start, end, stamp"), std::string::npos);
  EXPECT_NE(bad("prior:\n  extrinsics: {robot_to_imu: [1, 2, 3]}\n").find("6 numbers"), std::string::npos);
  EXPECT_NE(bad("prior:\n  speed: 3\n").find("prior.speed"), std::string::npos);
}
