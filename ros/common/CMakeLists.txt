# wiln_ros_msgs: ROS message headers usable from C++20 (msgs.hpp) and the wiln → message conversions shared by
# the bag writer and the nodes (convert.hpp). ROS-side code only: its headers include ROS headers.
add_library(wiln_ros_msgs STATIC ${CMAKE_CURRENT_SOURCE_DIR}/src/convert.cpp)
target_include_directories(wiln_ros_msgs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(wiln_ros_msgs PUBLIC wiln_core wiln_ros_deps PRIVATE wiln_options)
set_target_properties(wiln_ros_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)
