#pragma once
// Localization of every lidar sweep in the map (report §3.6, Fig. 6): the 100 Hz prior (Madgwick + wheel
// odometry, §3.1) deskews the sweep and predicts the lidar pose; ICP (§3.2) refines it against the local map.
//
// Frames: the prior integrates in its own odometry frame 𝒪 (drifts); the map frame 𝒢 is the teach's. The
// localizer keeps the correction T_𝒢𝒪, updated by each accepted registration, so that the robot pose at any
// instant (the controller runs at 20 Hz, between sweeps) is T_𝒢ℛ(t) = T_𝒢𝒪 · T_𝒪ℛ(t) from the newest prior.
//
// A registration is accepted only when it passes the checks of issue 6: the ICP stopped usably (converged or
// hit i_max), its overlap is above a floor, and it did not jump from the prior further than the prior can
// plausibly be wrong in one sweep. A rejected sweep leaves the correction unchanged and says why.
#include <memory>
#include <optional>
#include <string>

#include "wiln/core/config.hpp"
#include "wiln/core/point_cloud.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/prior/deskew.hpp"
#include "wiln/prior/prior_config.hpp"
#include "wiln/prior/prior_integrator.hpp"
#include "wiln/registration/icp.hpp"

namespace wiln::teach_repeat {

struct LocalizationChecks {
  // The scan overlap (IcpResult::overlap, the report's §5.3 measure: reading points within
  // registration.overlap_distance of the map at the solution). A good registration in a dense map reads near 1;
  // snow accumulation and map change lower it (the report's R9: far less overlap where initialization failed).
  double min_overlap = 0.35;
  // Reading points left after the reading filters below which no registration is accepted: a lidar mostly
  // blocked (mud, a person in front) leaves a handful of points that ICP aligns "perfectly" (overlap 1, small
  // jump) without constraining the pose. An RS-32 sweep keeps ≈ 38 000.
  int min_reading_points = 200;
  // Largest plausible prior error accumulated since the last accepted registration: wheel odometry slips a
  // few percent on snow, so at 1.5 m/s a 0.1 s sweep cannot move the estimate by a metre. A bigger correction
  // is a wrong ICP minimum (the report's R11: "a large drift in localization"), not a measurement.
  double max_jump_translation = 0.5;  // m
  double max_jump_rotation = 0.1;     // rad (5.7°)
  // The prior's error grows while no registration is accepted, and a fixed bound then refuses every sweep after
  // a long enough stretch for good (the prior never learns). The bound grows with what the prior could not see
  // since the last accepted registration (PriorIntegrator::Unseen, at the sweep's time), so that the first good
  // registration after the stretch can be taken; the overlap check still applies, and the growth is capped near
  // ICP's basin (beyond it the robot needs an operator's pose anyway).
  //  - translation: drift_per_metre × the metres the prior integrated (odometry slip on snow: a teach driven on
  //    through a blocked lidar) + blind_speed × the seconds it could not see translation (wheel odometry stale,
  //    an IMU gap: a driver or the localizing process stalled while the robot moved), at most
  //    max_widening_translation;
  //  - rotation: blind_yaw_rate × the seconds of IMU gaps only (with stale wheels the gyro still sees every
  //    turn), at most max_widening_rotation.
  double drift_per_metre = 0.05;
  double blind_speed = 2.0;     // m/s: above Table 1's v_max (1.5 m/s)
  double blind_yaw_rate = 1.0;  // rad/s: Table 1's ω_m
  double max_widening_translation = 2.0;  // m
  double max_widening_rotation = 0.5;     // rad
};

LocalizationChecks read_localization_checks(config::Section section);

struct LocalizerConfig {
  prior::PriorConfig prior;
  registration::IcpConfig icp;
  LocalizationChecks checks;
};

struct SweepLocalization {
  double t = 0;                                   // time the (deskewed) sweep refers to
  bool accepted = false;
  std::string cause;                              // why it was rejected ("" when accepted)
  Isometry3 prior_map_lidar = Isometry3::Identity();    // T_𝒢ℒ predicted
  Isometry3 map_lidar = Isometry3::Identity();          // T_𝒢ℒ estimated (= prior when rejected)
  Isometry3 map_robot = Isometry3::Identity();          // T_𝒢ℛ at t
  bool has_pose = false;  // false when deskew or the prior failed: the poses above are then not set (identity)
  double jump_translation = 0, jump_rotation = 0; // |prior⁻¹ · estimate|
  // What the prior could not see since the last accepted registration, at this sweep's time (it widens the
  // jump bound); set whenever has_pose.
  prior::PriorIntegrator::Unseen unseen;
  double bound_translation = 0, bound_rotation = 0;  // the jump bounds this sweep was held to
  registration::IcpResult icp;
  prior::DeskewReport deskew;
  double deskew_ms = 0, icp_ms = 0;
};

class Localizer {
 public:
  explicit Localizer(LocalizerConfig config);

  // Sensor streams, in time order per stream (wheels before the IMU sample that should use them).
  void add_imu(const prior::ImuSample& s) { integrator_.add_imu(s); }
  void add_wheels(const prior::WheelSample& w) { integrator_.add_wheels(w); }
  // Recorded wheel odometry that gives a body twist (nav_msgs/Odometry) instead of track speeds.
  void add_body_velocity(const prior::BodyVelocity& v) { integrator_.add_body_velocity(v); }
  bool prior_ready() const { return !integrator_.trajectory().empty(); }
  double prior_newest() const;

  // Sets the map pose of the robot at time t (teach: identity at the start; repeat: the operator-given pose).
  // `dead_reckoned`: the pose is the prior's own estimate, not an independent one (a recorded robot cannot be put
  // back: the replay gives it its own pose again), so what the prior could not see since the last accepted
  // registration keeps widening the jump bound; otherwise the widening starts again at t.
  void initialize(const Isometry3& map_robot, double t, bool dead_reckoned = false);
  bool initialized() const { return initialized_; }

  // T_𝒢ℛ at t through the newest prior (throws wiln::Error if the prior does not cover t).
  Isometry3 robot_pose(double t) const;
  Isometry3 lidar_pose(double t) const { return robot_pose(t) * config_.prior.robot_to_lidar; }

  // Deskews `sweep` in place (lidar frame, per-point time) and registers it against `reference` (map frame).
  // Throws wiln::Error only for programming errors (not initialized); every sensor or ICP problem is a
  // rejected SweepLocalization with its cause.
  SweepLocalization localize(PointCloud& sweep, std::shared_ptr<const registration::Reference> reference);

  const LocalizerConfig& config() const { return config_; }
  const prior::PriorIntegrator& integrator() const { return integrator_; }
  const Isometry3& map_from_odometry() const { return map_odom_; }

 private:
  void anchor(double t) { anchor_ = integrator_.unseen_at(t); }  // the jump bound's widening starts again at t
  LocalizerConfig config_;
  prior::Warnings warnings_;
  prior::PriorIntegrator integrator_;
  prior::Deskewer deskewer_;
  registration::Icp icp_;
  Isometry3 map_odom_ = Isometry3::Identity();
  // The integrator's Unseen at the time of initialize() or of the last accepted registration.
  prior::PriorIntegrator::Unseen anchor_;
  bool initialized_ = false;
};

}  // namespace wiln::teach_repeat
