#pragma once
// wiln types ↔ ROS messages, shared by the bag writer and the nodes (the message side of ros/bag's
// reader/writer and of the node topics). Includes msgs.hpp: only ROS-side translation units use it.
#include <string>

#include "wiln/core/point_cloud.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/ros/msgs.hpp"

namespace wiln::rosmsg {

inline double seconds(const ros::Time& t) { return static_cast<double>(t.sec) + 1e-9 * static_cast<double>(t.nsec); }
// Seconds → ros::Time; throws wiln::Error outside ROS time (1 ns .. 2^32 s), naming `what`.
ros::Time to_ros_time(double t, const std::string& what);

template <class Pose>
void set_pose(Pose& p, const Isometry3& T) {
  const Eigen::Quaterniond q(T.linear());
  p.position.x = T.translation().x();
  p.position.y = T.translation().y();
  p.position.z = T.translation().z();
  p.orientation.x = q.x();
  p.orientation.y = q.y();
  p.orientation.z = q.z();
  p.orientation.w = q.w();
}
template <class Transform>
void set_transform(Transform& t, const Isometry3& T) {
  const Eigen::Quaterniond q(T.linear());
  t.translation.x = T.translation().x();
  t.translation.y = T.translation().y();
  t.translation.z = T.translation().z();
  t.rotation.x = q.x();
  t.rotation.y = q.y();
  t.rotation.z = q.z();
  t.rotation.w = q.w();
}
// A normalised quaternion pose (an all-zero quaternion, as some drivers send, is the identity).
Isometry3 isometry(double x, double y, double z, double qx, double qy, double qz, double qw);
template <class Pose>
Isometry3 pose_of(const Pose& p) {
  return isometry(p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y, p.orientation.z,
                  p.orientation.w);
}

// PointCloud2 with x y z float32, ring uint16, every other 1-D descriptor float32 under its name, n-D ones as
// NAME_0.. (the bag writer's layout; per-point `time` in seconds from the stamp, the Velodyne convention).
PointCloud2 to_point_cloud2(const PointCloud& cloud, const std::string& what);

}  // namespace wiln::rosmsg
