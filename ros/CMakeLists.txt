# ROS 1 adapters (docs/ros.md). Built only when Debian's ROS 1 packages are found (scripts/install-deps
# installs them); otherwise the rest of wiln builds as before and `wiln bag` says it was built without ROS.
# The core library (src/wiln) never includes a ROS header: these targets convert ROS messages to wiln types.
#
# No catkin: the libraries are found through pkg-config where Debian ships a working .pc file, by plain name
# otherwise (rosbag_storage.pc requires a pluginlib.pc that Debian does not ship; see
# ../shared/reference/ROS1-ON-DEBIAN.md).
find_package(PkgConfig QUIET)
set(WILN_ROS_FOUND OFF)
set(_wiln_ros_missing "")
if(PkgConfig_FOUND)
  pkg_check_modules(WILN_ROS_PC QUIET IMPORTED_TARGET roscpp_serialization rostime cpp_common roslz4 console_bridge)
  if(NOT WILN_ROS_PC_FOUND)
    list(APPEND _wiln_ros_missing "pkg-config: roscpp_serialization rostime cpp_common roslz4 console_bridge")
  endif()
else()
  list(APPEND _wiln_ros_missing pkg-config)
endif()
find_library(WILN_ROSBAG_STORAGE_LIB rosbag_storage)
find_path(WILN_ROSBAG_INCLUDE rosbag/bag.h)
find_path(WILN_SENSOR_MSGS_INCLUDE sensor_msgs/PointCloud2.h)
find_path(WILN_NAV_MSGS_INCLUDE nav_msgs/Odometry.h)
find_path(WILN_TF2_MSGS_INCLUDE tf2_msgs/TFMessage.h)
find_path(WILN_PLUGINLIB_INCLUDE pluginlib/class_loader.hpp PATH_SUFFIXES pluginlib)
find_path(WILN_CLASS_LOADER_INCLUDE class_loader/class_loader.hpp PATH_SUFFIXES class_loader)
find_path(WILN_RCUTILS_INCLUDE rcutils/types.h PATH_SUFFIXES rcutils)
find_path(WILN_RCPPUTILS_INCLUDE rcpputils/shared_library.hpp PATH_SUFFIXES rcpputils)
find_path(WILN_AMENT_INDEX_INCLUDE ament_index_cpp/get_resource.hpp PATH_SUFFIXES ament_index_cpp)
find_package(Boost QUIET COMPONENTS filesystem)
find_package(BZip2 QUIET)
foreach(v WILN_ROSBAG_STORAGE_LIB WILN_ROSBAG_INCLUDE WILN_SENSOR_MSGS_INCLUDE WILN_NAV_MSGS_INCLUDE
          WILN_TF2_MSGS_INCLUDE WILN_PLUGINLIB_INCLUDE WILN_CLASS_LOADER_INCLUDE WILN_RCUTILS_INCLUDE
          WILN_RCPPUTILS_INCLUDE WILN_AMENT_INDEX_INCLUDE)
  if(NOT ${v})
    list(APPEND _wiln_ros_missing ${v})
  endif()
endforeach()
if(NOT Boost_FOUND)
  list(APPEND _wiln_ros_missing boost_filesystem)
endif()
if(NOT BZip2_FOUND)
  list(APPEND _wiln_ros_missing libbz2)
endif()

if(_wiln_ros_missing)
  message(STATUS "wiln: ROS 1 not found (missing: ${_wiln_ros_missing}); building without ROS support "
                 "(scripts/install-deps installs it)")
  return()
endif()
set(WILN_ROS_FOUND ON PARENT_SCOPE)
message(STATUS "wiln: ROS 1 found (rosbag_storage: ${WILN_ROSBAG_STORAGE_LIB}); building the bag adapter")

# Everything a translation unit including ROS message and rosbag headers needs.
add_library(wiln_ros_deps INTERFACE)
target_include_directories(wiln_ros_deps SYSTEM INTERFACE
  ${WILN_ROSBAG_INCLUDE} ${WILN_SENSOR_MSGS_INCLUDE} ${WILN_NAV_MSGS_INCLUDE} ${WILN_TF2_MSGS_INCLUDE}
  ${WILN_PLUGINLIB_INCLUDE} ${WILN_CLASS_LOADER_INCLUDE} ${WILN_RCUTILS_INCLUDE} ${WILN_RCPPUTILS_INCLUDE}
  ${WILN_AMENT_INDEX_INCLUDE})
target_link_libraries(wiln_ros_deps INTERFACE ${WILN_ROSBAG_STORAGE_LIB} PkgConfig::WILN_ROS_PC Boost::filesystem
  BZip2::BZip2)

add_subdirectory(common)
add_subdirectory(bag)
target_link_libraries(wiln_ros_bag PRIVATE wiln_ros_msgs)

# The nodes (wiln_mapper, wiln_path_follower, wiln_sim; ros/nodes) need the ROS client library on top:
# roscpp and the node-side message/service headers. Without them only the bag adapter is built.
set(_wiln_nodes_missing "")
pkg_check_modules(WILN_ROSCPP_PC QUIET IMPORTED_TARGET roscpp rosconsole xmlrpcpp)
if(NOT WILN_ROSCPP_PC_FOUND)
  list(APPEND _wiln_nodes_missing "pkg-config: roscpp rosconsole xmlrpcpp")
endif()
find_path(WILN_STD_SRVS_INCLUDE std_srvs/Trigger.h)
find_path(WILN_DIAGNOSTIC_MSGS_INCLUDE diagnostic_msgs/DiagnosticArray.h)
find_path(WILN_ROSGRAPH_MSGS_INCLUDE rosgraph_msgs/Clock.h)
find_path(WILN_GEOMETRY_MSGS_INCLUDE geometry_msgs/Twist.h)
foreach(v WILN_STD_SRVS_INCLUDE WILN_DIAGNOSTIC_MSGS_INCLUDE WILN_ROSGRAPH_MSGS_INCLUDE WILN_GEOMETRY_MSGS_INCLUDE)
  if(NOT ${v})
    list(APPEND _wiln_nodes_missing ${v})
  endif()
endforeach()
if(_wiln_nodes_missing)
  message(STATUS "wiln: ROS nodes not built (missing: ${_wiln_nodes_missing}; scripts/install-deps installs them)")
  return()
endif()
message(STATUS "wiln: roscpp found; building the ROS nodes (wiln_mapper, wiln_path_follower, wiln_sim)")
add_subdirectory(nodes)
