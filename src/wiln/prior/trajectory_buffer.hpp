#pragma once
// Timestamped robot poses at IMU rate (the report's 100 Hz prior, §3.1) and the pose at any time:
// SE(3) interpolation between neighbouring samples (slerp of the rotation, lerp of the translation), an
// explicit and bounded extrapolation past the newest sample, and a clear error before the oldest one, inside
// a gap, or too far past the end. Poses are T_world_robot (p_world = T · p_robot).
#include <Eigen/Geometry>
#include <cstddef>
#include <deque>
#include <string>

#include "wiln/core/transform.hpp"

namespace wiln::prior {

enum class Extrapolation {
  None,              // any time past the newest sample is an error
  Hold,              // the newest pose, unchanged, up to max_extrapolation
  ConstantVelocity,  // the last step's twist continued, up to max_extrapolation
};

struct TrajectoryOptions {
  Extrapolation extrapolation = Extrapolation::ConstantVelocity;
  // s past the newest sample that may be extrapolated. A lidar sweep ends up to one sweep (0.1 s at 10 Hz)
  // after the newest IMU sample handled when the scan arrives; beyond that the prior is a guess.
  double max_extrapolation = 0.1;
  // s: two consecutive samples further apart than this are a gap; a time inside it is an error (an IMU
  // dropout must not be silently bridged by a straight line).
  double max_gap = 0.05;
  // s of history kept (older samples are dropped as new ones arrive); 0 keeps everything (offline use).
  double max_duration = 0;
};

struct StampedPose {
  double t = 0;
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Isometry3 isometry() const;
};

class TrajectoryBuffer {
 public:
  explicit TrajectoryBuffer(TrajectoryOptions options = {}) : opt_(options) {}

  // Appends a pose; t must be after the newest one (throws wiln::Error otherwise).
  void push(double t, const Isometry3& T_world_robot);
  void push(const StampedPose& pose);

  // T_world_robot at t. Throws wiln::Error (message names t and the covered interval) when t is before the
  // first sample, inside a gap, or past the end further than the extrapolation policy allows.
  Isometry3 at(double t) const;
  StampedPose pose_at(double t) const;
  // Motion from t_from to t_to in the robot frame at t_from: T(t_from)⁻¹ · T(t_to).
  Isometry3 relative(double t_from, double t_to) const;
  // Whether at(t) would succeed.
  bool covers(double t) const;

  bool empty() const { return poses_.empty(); }
  std::size_t size() const { return poses_.size(); }
  double start_time() const;  // throws when empty
  double end_time() const;    // throws when empty
  const std::deque<StampedPose>& poses() const { return poses_; }
  const TrajectoryOptions& options() const { return opt_; }

 private:
  // Empty string when t is queryable, else the reason.
  std::string why_not(double t) const;
  TrajectoryOptions opt_;
  std::deque<StampedPose> poses_;
};

// Slerp + lerp between a and b at fraction f ∈ [0, 1] (f outside extrapolates along the same geodesic).
StampedPose interpolate(const StampedPose& a, const StampedPose& b, double f);

}  // namespace wiln::prior
