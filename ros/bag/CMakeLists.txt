# wiln_ros_bag: ROS 1 bags ↔ wiln types (reader.hpp, cloud.hpp, writer.hpp). Its public headers include no
# ROS header; the ROS dependencies are PRIVATE.
file(GLOB WILN_ROS_BAG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(wiln_ros_bag STATIC ${WILN_ROS_BAG_SOURCES})
add_library(wiln::ros_bag ALIAS wiln_ros_bag)
target_include_directories(wiln_ros_bag PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(wiln_ros_bag PUBLIC wiln_core wiln_prior wiln_sim PRIVATE wiln_ros_deps wiln_options)
set_target_properties(wiln_ros_bag PROPERTIES POSITION_INDEPENDENT_CODE ON)
