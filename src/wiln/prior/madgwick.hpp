#pragma once
// Madgwick attitude filter, IMU form (gyroscope + accelerometer), after Madgwick, Harrison & Vaidyanathan,
// "Estimation of IMU and MARG orientation using a gradient descent algorithm" (ICORR 2011), eqs. 25–27 and
// 42–44: the gyro rate is integrated and a normalised gradient-descent step of gain β pulls the estimated
// gravity direction toward the measured specific force. The report's prior (§3.1) uses it at 100 Hz.
//
// Convention: orientation() is q_world_imu (v_world = q · v_imu), world z up; with no magnetometer the yaw is
// unobservable and starts at 0.
//
// Deviations from the paper's reference code, each for a reason a field robot meets:
// - the gyro term is integrated exactly for a rate that is linear between samples (trapezoid rate, quaternion
//   exponential) instead of a first-order Euler step, so that constant-rate motion carries no integration
//   error and a long gap is not a straight-line extrapolation of q;
// - an accelerometer reading whose norm is far from 1 g (impacts, hard braking) skips the correction: it is
//   not a gravity measurement;
// - a vanishing gradient (estimate already exact) skips the correction instead of normalising a zero vector;
// - non-finite, duplicated and out-of-order samples are rejected and counted, long gaps are counted;
// - an optional gyro bias is taken from a stationary initial window.
#include <Eigen/Geometry>
#include <cstdint>
#include <span>

#include "wiln/prior/samples.hpp"
#include "wiln/prior/warnings.hpp"

namespace wiln::prior {

struct MadgwickOptions {
  // β, rad/s-ish (quaternion-rate units). imu_filter_madgwick's default is 0.1; on a vibrating tracked robot
  // 0.02 halves the tilt error (config/wiln.yaml gives the measurement).
  double gain = 0.02;
  double gravity = 9.80665;        // m/s²
  double accel_rejection = 0.25;   // skip the correction when | ‖a‖/g − 1 | exceeds this
  double max_dt = 0.05;            // s: a larger step between samples is a gap (counted and reported)
  int init_samples = 20;           // accelerometer samples averaged for the initial roll/pitch
  bool estimate_gyro_bias = true;  // take the gyro mean of a stationary initial window as its bias
  double stationary_gyro = 0.02;   // rad/s: the initial window is stationary if the RMS spread of ω about its mean is below this
  double max_gyro_bias = 0.05;     // rad/s: ... its mean rate (the bias estimate) below this (more is a turn) ...
  double stationary_accel = 0.2;   // m/s²: ... and the std of ‖a‖ is below this
};

class MadgwickFilter {
 public:
  enum class Step { Corrected, GyroOnly, Rejected };

  struct Stats {
    std::int64_t accepted = 0;
    std::int64_t accel_skipped = 0;     // correction skipped: ‖a‖ far from g (or zero)
    std::int64_t rejected_non_finite = 0;
    std::int64_t rejected_out_of_order = 0;  // t ≤ previous t (duplicates included)
    std::int64_t gaps = 0;
    double longest_gap = 0;
  };

  explicit MadgwickFilter(MadgwickOptions options = {}, Warnings* warnings = nullptr);

  // Attitude from the mean specific force of `window` (roll and pitch; yaw 0) at window.front().t, the gyro
  // bias from its mean when the window is stationary (and estimate_gyro_bias). Returns whether it was
  // stationary. Throws wiln::Error when the window is empty or holds no finite sample.
  // `moving`: another sensor (wheel odometry) saw the robot move during the window: then it is not stationary
  // whatever the gyro says (a slow steady turn looks like a bias to the gyro alone).
  bool initialize(std::span<const ImuSample> window, bool moving = false);
  // Explicit attitude (e.g. a test's wrong start, or a pose handed over from ICP).
  void initialize(const Eigen::Quaterniond& q_world_imu, double t, const Eigen::Vector3d& gyro = Eigen::Vector3d::Zero());

  // One sample after initialisation (an uninitialised filter initialises from this sample alone).
  Step update(const ImuSample& s);

  bool initialized() const { return initialized_; }
  const Eigen::Quaterniond& orientation() const { return q_; }
  double time() const { return t_; }
  const Eigen::Vector3d& gyro_bias() const { return bias_; }
  void set_gyro_bias(const Eigen::Vector3d& b) { bias_ = b; }
  // Replaces the attitude only (e.g. re-anchoring the unobservable yaw); time, rates and stats are kept.
  void set_orientation(const Eigen::Quaterniond& q_world_imu) { q_ = q_world_imu.normalized(); }
  const Stats& stats() const { return stats_; }
  const MadgwickOptions& options() const { return opt_; }

  // Roll/pitch attitude (yaw 0) whose gravity direction matches specific force `a` (any non-zero norm).
  static Eigen::Quaterniond attitude_from_gravity(const Eigen::Vector3d& a);

 private:
  MadgwickOptions opt_;
  Warnings* warnings_;
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d bias_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_gyro_ = Eigen::Vector3d::Zero();
  double t_ = 0;
  bool initialized_ = false;
  Stats stats_;
};

}  // namespace wiln::prior
