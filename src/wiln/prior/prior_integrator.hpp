#pragma once
// The report's localization prior (§3.1): orientation from the Madgwick filter, linear displacement from
// wheel odometry rotated by that orientation and integrated in 3-D, one robot pose per IMU sample.
//
// Frames: world (z up, yaw 0 at the start, origin at the robot's start), robot (x forward, z up), IMU and
// lidar fixed on the robot through the extrinsics T_robot_imu and T_robot_lidar (p_robot = T · p_sensor).
// Streams: wheel / body-velocity samples are held (zero-order) until the next one; an IMU sample uses the
// newest one at or before its own time, so feed both streams in time order.
#include <cmath>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <vector>

#include "wiln/core/transform.hpp"
#include "wiln/prior/madgwick.hpp"
#include "wiln/prior/time_jump_gate.hpp"
#include "wiln/prior/samples.hpp"
#include "wiln/prior/trajectory_buffer.hpp"
#include "wiln/prior/warnings.hpp"
#include "wiln/prior/wheel_odometry.hpp"

namespace wiln::prior {

struct IntegratorOptions {
  MadgwickOptions madgwick;
  SkidSteerOptions odometry;
  TrajectoryOptions trajectory;
  Isometry3 robot_to_imu = Isometry3::Identity();  // T_robot_imu
  // s: a wheel sample older than this is stale; the robot is then taken as not translating (and warned).
  double wheel_timeout = 0.5;
  // Subtract the centripetal acceleration ω × (v + ω × r_imu) (gyro rate, wheel velocity, IMU lever arm)
  // from the specific force before the Madgwick correction: a skid-steer turning at 1 rad/s and 1 m/s
  // feels 1 m/s² sideways, which the plain filter reads as a 5.8° roll.
  bool compensate_centripetal = true;
  // Subtract the longitudinal acceleration dv/dt of the wheel velocity as well: accelerating from rest at
  // 0.5 m/s² reads as a 2.9° pitch otherwise, and a map built with 4-DOF registration (roll and pitch from
  // this prior, §3.2) is tilted by exactly that much (measured in the simulator: 3.8° pitch error and 1 m of
  // teach drift within 6 m of the start without it).
  bool compensate_linear_acceleration = true;
  // s: an IMU or wheel sample stamped more than this after the previous one is held until the next sample
  // shows whether it was a real gap (the next continues from it, within this) or a mis-stamped message (dropped
  // and warned). Without this, one message stamped in the future stops the stream. It must exceed the streams'
  // sample intervals: a stream whose every interval is longer would have every sample dropped.
  double max_time_jump = 1.0;
};

class PriorIntegrator {
 public:
  explicit PriorIntegrator(IntegratorOptions options = {}, Warnings* warnings = nullptr);

  void add_wheels(const WheelSample& w);          // through skid_steer() (odometry.scale applied there)
  // A body-velocity twist (e.g. nav_msgs/Odometry from a base controller): odometry.scale is applied to its
  // linear part, as to wheel speeds (the base controller does not know the tracks' slip on snow either).
  void add_body_velocity(const BodyVelocity& v);
  // One IMU sample. The first init_samples samples are buffered to initialise the attitude, then their
  // poses are emitted; afterwards each accepted sample appends one pose. Returns how many poses were added.
  int add_imu(const ImuSample& s);
  // The end of the streams (offline): a sample the jump gates still hold (a last one after a jump, which nothing
  // followed to confirm) is dropped and warned (`imu_last_held`, `wheel_last_held`).
  void finish();

  const TrajectoryBuffer& trajectory() const { return traj_; }
  TrajectoryBuffer& trajectory() { return traj_; }
  const MadgwickFilter& filter() const { return filter_; }
  bool stationary_start() const { return stationary_start_; }
  const IntegratorOptions& options() const { return opt_; }
  std::int64_t stale_wheel_steps() const { return stale_steps_; }
  // What the prior could not see, cumulative since the start (the localizer widens its jump bound by the part
  // since its last accepted registration: a stalled driver or process lets the robot move unseen, and the first
  // registration after it must be able to say so). At a time t: the value at the last integrated step at or
  // before t (the newest for a later t; history of the last 30 s).
  struct Unseen {
    // Seconds in which translation went unseen: integrated with wheel odometry missing or stale (the position
    // held), or beyond madgwick.max_dt in an IMU gap (the speed of its end held across it); each second once.
    double translation_blind_s = 0;
    double imu_gap_s = 0;    // beyond madgwick.max_dt in IMU gaps: the attitude bridged, the gyro not read
    double travelled_m = 0;  // distance integrated from the wheel speeds: odometry slip grows with it
    Unseen operator-(const Unseen& o) const {
      return {translation_blind_s - o.translation_blind_s, imu_gap_s - o.imu_gap_s, travelled_m - o.travelled_m};
    }
  };
  Unseen unseen_at(double t) const;
  // Whether a wheel / body-velocity sample at most wheel_timeout old exists at t (the odometry frame then
  // translates with the robot; without one the prior holds its position). A sample newer than t counts (the IMU
  // queue may lag behind the wheels' after a stall); a mis-stamped future one never gets here (the time-jump gate).
  bool velocity_fresh(double t) const { return velocity_ && t - velocity_->t <= opt_.wheel_timeout; }

 private:
  void step(const ImuSample& s);
  void add_imu_now(const ImuSample& s, int& added);  // past the jump gate
  void add_checked_velocity(const BodyVelocity& v);  // finite check, then the jump gate
  void add_velocity(const BodyVelocity& v);          // past the jump gate, already scaled
  Eigen::Quaterniond robot_attitude() const;  // q_world_robot from the filter's q_world_imu
  Eigen::Vector3d body_velocity_at(double t);       // counts and warns when missing / stale
  Eigen::Vector3d fresh_velocity(double t) const;     // zero when missing / stale, silently
  ImuSample compensated(const ImuSample& s) const;   // centripetal term removed (when enabled)

  IntegratorOptions opt_;
  // Owned when none was given; on the heap so that a copied or moved object still points at live warnings.
  std::shared_ptr<Warnings> own_warnings_;
  Warnings* warnings_;
  MadgwickFilter filter_;
  TrajectoryBuffer traj_;
  Eigen::Quaterniond q_imu_robot_;
  std::vector<ImuSample> init_window_, init_compensated_;
  std::optional<BodyVelocity> velocity_;
  std::optional<BodyVelocity> acceleration_;  // dv/dt between the last two wheel samples (t: the newer one)
  Eigen::Vector3d position_ = Eigen::Vector3d::Zero();
  bool stationary_start_ = false;
  std::int64_t stale_steps_ = 0;
  Unseen unseen_;
  std::deque<std::pair<double, Unseen>> unseen_history_;  // (step time, cumulative), last 30 s
  std::optional<double> first_query_;  // time of the first pose integrated (before any wheel sample)
  // Wheel samples while the attitude initialises: their mean says whether the robot moved (then the gyro mean
  // is no bias). A mean, not any one sample: the encoders' noise alone reads ≈ 0.01 rad/s at rest.
  double init_speed_sum_ = 0, init_yaw_rate_sum_ = 0;
  int init_wheel_samples_ = 0;
  // Samples in a row stamped far (> max_time_jump) before the initialisation window, continuing from each other.
  int init_behind_run_ = 0;
  double init_behind_last_ = 0;
  bool wheels_moved() const;
  void clear_init_window();
  TimeJumpGate<ImuSample> imu_gate_;
  TimeJumpGate<BodyVelocity> wheel_gate_;
};

}  // namespace wiln::prior
