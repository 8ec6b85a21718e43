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

#include "wiln/ros/convert.hpp"  // seconds()
#include "wiln/ros/msgs.hpp"     // MsgAlloc and the message aliases, shared with the nodes (ros/common)

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/NavSatFix.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_msgs/TFMessage.h>

namespace wiln::bag::detail {
// The message aliases (Imu, PointCloud2, Odometry, TFMessage, ...) and seconds() are ros/common's.
using namespace wiln::rosmsg;

inline ros::Time ros_time(double s) {
  ros::Time t;
  t.fromSec(s);
  return t;
}
}  // namespace wiln::bag::detail
