<?xml version="1.0"?>
<!-- For roslaunch only (wiln is built with plain CMake, not catkin): ros/nodes/CMakeLists.txt copies this file
     and ros/launch/*.launch next to the node executables in the build tree, so that with
     ROS_PACKAGE_PATH=<build>/ros/nodes `roslaunch wiln wiln_sim.launch` finds both. -->
<package format="2">
  <name>wiln</name>
  <version>0.1.0</version>
  <description>WILN lidar teach and repeat: wiln_mapper, wiln_path_follower and the wiln_sim simulator node.</description>
  <maintainer email="wiln@example.org">wiln</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>cmake</buildtool_depend>
  <depend>roscpp</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>tf2_msgs</depend>
  <exec_depend>rosgraph_msgs</exec_depend>
</package>
