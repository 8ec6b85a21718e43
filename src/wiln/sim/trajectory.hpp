#pragma once
// Timestamped poses with interpolation: the simulator records the vehicle pose at every physics step, and
// the lidar asks for the pose at each firing time within a sweep (linear in position, slerp in rotation),
// which is what makes a moving robot's sweep skewed.
#include <deque>

#include "wiln/core/transform.hpp"

namespace wiln::sim {

struct StampedPose {
  double t = 0;
  Isometry3 pose = Isometry3::Identity();
};

class PoseBuffer {
 public:
  explicit PoseBuffer(double keep_seconds = 1.0) : keep_(keep_seconds) {}
  void push(double t, const Isometry3& pose);  // times must increase
  // Pose at t, clamped to the buffered interval. Throws wiln::Error when empty.
  Isometry3 at(double t) const;
  bool empty() const { return buf_.empty(); }
  double latest() const { return buf_.empty() ? 0 : buf_.back().t; }

 private:
  double keep_;
  std::deque<StampedPose> buf_;
};

Isometry3 interpolate(const Isometry3& a, const Isometry3& b, double f);

}  // namespace wiln::sim
