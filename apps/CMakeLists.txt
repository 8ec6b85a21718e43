find_package(CLI11 REQUIRED)
# The command-line program `wiln`: one source file per subcommand (apps/wiln/cmd_*.cpp).
file(GLOB WILN_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/wiln/*.cpp)
add_executable(wiln_cli ${WILN_CLI_SOURCES})
set_target_properties(wiln_cli PROPERTIES OUTPUT_NAME wiln RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(wiln_cli PRIVATE wiln CLI11::CLI11 wiln_options)
# `wiln bag` (apps/wiln/cmd_bag.cpp) uses the ROS 1 bag adapter when it was built (ros/CMakeLists.txt).
if(TARGET wiln_ros_bag)
  target_link_libraries(wiln_cli PRIVATE wiln_ros_bag)
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/wiln/cmd_bag.cpp ${CMAKE_CURRENT_SOURCE_DIR}/wiln/bag_replay.cpp
               ${CMAKE_CURRENT_SOURCE_DIR}/wiln/cmd_sim.cpp
               APPEND PROPERTY COMPILE_DEFINITIONS WILN_HAVE_ROS=1)
endif()
