#pragma once
// The ROS 1 message headers, usable from C++20. The generated message structs (gencpp) spell their member
// types as `ContainerAllocator::template rebind<T>::other`, which std::allocator lost in C++20, so
// `sensor_msgs::Imu` (= Imu_<std::allocator<void>>) does not compile in C++20. wiln instantiates the same
// templates with MsgAlloc, an allocator that still has rebind: the wire format, the MD5 sums and the
// datatypes are the templates' own, so these messages are read from and written to bags exactly like the
// originals. Strings stay std::string (rebind<char> is std::allocator<char>).
//
// Only the adapter's .cpp files include this (it pulls in rosbag, boost and the message headers).
#include <memory>
#include <type_traits>

#include "wiln/ros/msgs.hpp"  // MsgAlloc, shared with the nodes (ros/common)

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/NavSatFix.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_msgs/TFMessage.h>

namespace wiln::bag::detail {
using rosmsg::MsgAlloc;
using A = MsgAlloc<void>;
using Imu = sensor_msgs::Imu_<A>;
using PointCloud2 = sensor_msgs::PointCloud2_<A>;
using PointField = sensor_msgs::PointField_<A>;
using NavSatFix = sensor_msgs::NavSatFix_<A>;
using Odometry = nav_msgs::Odometry_<A>;
using TFMessage = tf2_msgs::TFMessage_<A>;
using TransformStamped = geometry_msgs::TransformStamped_<A>;
using Header = std_msgs::Header_<A>;

inline double seconds(const ros::Time& t) { return static_cast<double>(t.sec) + 1e-9 * static_cast<double>(t.nsec); }
inline ros::Time ros_time(double s) {
  ros::Time t;
  t.fromSec(s);
  return t;
}
}  // namespace wiln::bag::detail
