# The ROS 1 nodes (docs/ros.md): wiln_mapper, wiln_path_follower, wiln_sim. Plain roscpp, no catkin; the
# executables land in the build's ros/nodes folder, which the launch files find through package.xml
# (ros/package.xml, ROS_PACKAGE_PATH) or by absolute path.
add_library(wiln_ros_node_support STATIC src/node_support.cpp)
target_include_directories(wiln_ros_node_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(wiln_ros_node_support SYSTEM PUBLIC ${WILN_STD_SRVS_INCLUDE} ${WILN_DIAGNOSTIC_MSGS_INCLUDE}
                           ${WILN_ROSGRAPH_MSGS_INCLUDE} ${WILN_GEOMETRY_MSGS_INCLUDE})
target_link_libraries(wiln_ros_node_support PUBLIC wiln_ros_msgs wiln_ros_bag wiln_ros_deps PkgConfig::WILN_ROSCPP_PC
                      wiln_core wiln_prior PRIVATE wiln_options)
target_compile_definitions(wiln_ros_node_support PRIVATE WILN_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/config/wiln.yaml")

add_executable(wiln_mapper src/mapper_node.cpp)
target_link_libraries(wiln_mapper PRIVATE wiln_ros_node_support wiln_teach_repeat wiln_options)
add_executable(wiln_path_follower src/path_follower_node.cpp)
target_link_libraries(wiln_path_follower PRIVATE wiln_ros_node_support wiln_teach_repeat wiln_options)
add_executable(wiln_sim_node src/sim_node.cpp)
target_link_libraries(wiln_sim_node PRIVATE wiln_ros_node_support wiln_sim wiln_options)
# The executable is called wiln_sim (the node's name); the target is not, because wiln_sim is the simulator
# library's target.
set_target_properties(wiln_sim_node PROPERTIES OUTPUT_NAME wiln_sim)

# roslaunch finds a package by its package.xml on ROS_PACKAGE_PATH and the node executables by searching the
# package folder: put package.xml and the launch files next to the executables (re-copied on every configure).
configure_file(${PROJECT_SOURCE_DIR}/ros/package.xml ${CMAKE_CURRENT_BINARY_DIR}/package.xml COPYONLY)
file(GLOB WILN_LAUNCH_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/ros/launch/*)
foreach(f ${WILN_LAUNCH_FILES})
  get_filename_component(n ${f} NAME)
  configure_file(${f} ${CMAKE_CURRENT_BINARY_DIR}/launch/${n} COPYONLY)
endforeach()
