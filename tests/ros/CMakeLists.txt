# ROS 1 bag adapter tests (label `ros`): only when the adapter was built (ros/CMakeLists.txt found ROS 1).
if(TARGET wiln_ros_bag)
  file(GLOB WILN_ROS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  wiln_add_test(wiln_ros_tests SOURCES ${WILN_ROS_TESTS} DEPS wiln_ros_bag wiln_prior wiln_sim wiln_ros_deps LABELS ros)
  # The tests write raw ROS messages (e.g. a PointCloud2 without z) through the adapter's private header.
  target_include_directories(wiln_ros_tests PRIVATE ${PROJECT_SOURCE_DIR}/ros/bag/src)
endif()

# `wiln bag ...` end to end (the program built with the adapter).
if(TARGET wiln_ros_bag AND TARGET wiln_cli)
  wiln_add_test(wiln_ros_cli_tests SOURCES cli/test_cli_bag.cpp DEPS wiln_core LABELS ros)
  add_dependencies(wiln_ros_cli_tests wiln_cli)
  target_compile_definitions(wiln_ros_cli_tests PRIVATE WILN_BINARY="$<TARGET_FILE:wiln_cli>")
endif()
