#pragma once
// Skid-steer wheel odometry: body velocities from left/right wheel (or track) speeds. The report (§3.1) takes
// only the linear speed from the wheels and the attitude from the IMU, because a skid-steer's yaw from its
// wheels is the least reliable thing it measures; the yaw rate is still computed, for diagnostics and for
// consumers without an IMU.
#include "wiln/prior/samples.hpp"

namespace wiln::prior {

struct SkidSteerOptions {
  // Effective track width B, m: ω = (v_right − v_left) / B. Skid-steer platforms slip sideways when they
  // turn, so the effective B is larger than the geometric one (ROS diff_drive_controller's
  // wheel_separation × wheel_separation_multiplier).
  double track_width = 1.0;
  // Longitudinal scale factor s: v = s · (v_left + v_right) / 2. Tracks on snow slip: the public Warthog
  // configurations use ≈ 0.95 on wheels and ≈ 0.63 on tracks (ALGORITHMS.md §9).
  double scale = 1.0;
};

// v along the robot's x axis, ω about its z axis, at the wheel sample's time.
BodyVelocity skid_steer(const WheelSample& w, const SkidSteerOptions& options);

}  // namespace wiln::prior
