#include "wiln/prior/wheel_odometry.hpp"

namespace wiln::prior {

BodyVelocity skid_steer(const WheelSample& w, const SkidSteerOptions& o) {
  BodyVelocity b;
  b.t = w.t;
  b.linear = Eigen::Vector3d(o.scale * 0.5 * (w.left + w.right), 0.0, 0.0);
  b.yaw_rate = (w.right - w.left) / o.track_width;
  return b;
}

}  // namespace wiln::prior
