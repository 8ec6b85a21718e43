#include "wiln/core/reference_path.hpp"

#include <Eigen/Geometry>
#include <cmath>

namespace wiln {

ReferenceTrajectory reversed(const ReferenceTrajectory& trajectory) {
  ReferenceTrajectory r;
  if (trajectory.empty()) return r;
  r.reserve(trajectory.size());
  const std::int32_t last_segment = trajectory.back().segment, first_segment = trajectory.front().segment;
  const double t_last = trajectory.back().t;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (auto it = trajectory.rbegin(); it != trajectory.rend(); ++it) {
    ReferencePose p = *it;
    p.t = t_last - it->t;
    p.pose.linear() = it->pose.linear() * turn;  // yaw + π about the robot's own z axis
    p.segment = first_segment + (last_segment - it->segment);
    r.push_back(p);
  }
  return r;
}

}  // namespace wiln
