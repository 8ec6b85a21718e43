#pragma once
// The ROS 1 message and service headers, usable from C++20 (shared by the bag adapter and the nodes).
// gencpp's structs spell their member types `ContainerAllocator::template rebind<T>::other`, which
// std::allocator lost in C++20, so `sensor_msgs::Imu` (= Imu_<std::allocator<void>>) does not compile in a
// C++20 translation unit. wiln instantiates the same templates with MsgAlloc, an allocator that still has
// rebind: wire format, MD5 sums and datatypes are the templates' own, so these messages go to bags and over
// roscpp connections exactly like the originals. Strings stay std::string (rebind<char> is std::allocator).
//
// This header has the message types of bags (the bag packages only); node_msgs.hpp adds the node-side ones.
#include <memory>
#include <type_traits>

namespace wiln::rosmsg {
template <class T>
struct MsgAlloc : std::allocator<T> {
  MsgAlloc() noexcept = default;
  template <class U>
  MsgAlloc(const MsgAlloc<U>&) noexcept {}
  template <class U>
  struct rebind {
    using other = std::conditional_t<std::is_same_v<U, char>, std::allocator<char>, MsgAlloc<U>>;
  };
};
}  // namespace wiln::rosmsg

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/NavSatFix.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_msgs/TFMessage.h>

namespace wiln::rosmsg {
using A = MsgAlloc<void>;
using Imu = sensor_msgs::Imu_<A>;
using PointCloud2 = sensor_msgs::PointCloud2_<A>;
using PointField = sensor_msgs::PointField_<A>;
using NavSatFix = sensor_msgs::NavSatFix_<A>;
using Odometry = nav_msgs::Odometry_<A>;
using TFMessage = tf2_msgs::TFMessage_<A>;
using TransformStamped = geometry_msgs::TransformStamped_<A>;
using Header = std_msgs::Header_<A>;
}  // namespace wiln::rosmsg
