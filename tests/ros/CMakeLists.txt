# ROS 1 bag adapter tests (label `ros`): only when the adapter was built (ros/CMakeLists.txt found ROS 1).
if(TARGET wiln_ros_bag)
  file(GLOB WILN_ROS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  # fuzz/fuzz_cloud_message.cpp: the PointCloud2 converter's fuzz harness, called by test_cloud_corpus.cpp.
  wiln_add_test(wiln_ros_tests SOURCES ${WILN_ROS_TESTS} ${PROJECT_SOURCE_DIR}/fuzz/fuzz_cloud_message.cpp
                DEPS wiln_ros_bag wiln_prior wiln_sim wiln_ros_deps LABELS ros)
  # The tests write raw ROS messages (e.g. a PointCloud2 without z) through the adapter's private header.
  target_include_directories(wiln_ros_tests PRIVATE ${PROJECT_SOURCE_DIR}/ros/bag/src ${PROJECT_SOURCE_DIR}/fuzz)
  target_link_libraries(wiln_ros_tests PRIVATE wiln_ros_msgs)  # that header includes ros/common's msgs.hpp
  # fuzz/fuzz_bag.cpp: the bag reader's fuzz harness, replayed over fuzz/corpus/bag by corpus/test_bag_corpus.cpp
  # (its own binary: each harness defines the libFuzzer entry point).
  wiln_add_test(wiln_ros_bag_corpus_tests SOURCES corpus/test_bag_corpus.cpp ${PROJECT_SOURCE_DIR}/fuzz/fuzz_bag.cpp
                DEPS wiln_ros_bag wiln_prior LABELS ros)
  target_include_directories(wiln_ros_bag_corpus_tests PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
endif()

# `wiln bag ...` end to end (the program built with the adapter).
if(TARGET wiln_ros_bag AND TARGET wiln_cli)
  wiln_add_test(wiln_ros_cli_tests SOURCES cli/test_cli_bag.cpp DEPS wiln_core LABELS ros)
  add_dependencies(wiln_ros_cli_tests wiln_cli)
  target_compile_definitions(wiln_ros_cli_tests PRIVATE WILN_BINARY="$<TARGET_FILE:wiln_cli>")
endif()

# The nodes end to end over a real rosmaster (tests/ros/integration): only when the nodes were built.
if(TARGET wiln_mapper AND TARGET wiln_path_follower AND TARGET wiln_sim_node)
  add_executable(wiln_ros_nodes_test integration/test_ros_nodes.cpp)
  target_link_libraries(wiln_ros_nodes_test PRIVATE wiln_ros_node_support GTest::gtest GTest::gtest_main wiln_options)
  add_dependencies(wiln_ros_nodes_test wiln_mapper wiln_path_follower wiln_sim_node)
  target_compile_definitions(wiln_ros_nodes_test PRIVATE WILN_MAPPER_BINARY="$<TARGET_FILE:wiln_mapper>"
    WILN_FOLLOWER_BINARY="$<TARGET_FILE:wiln_path_follower>" WILN_SIM_BINARY="$<TARGET_FILE:wiln_sim_node>")
  # One CTest test (not gtest discovery): it owns a rosmaster on its own port, so it can run beside the others;
  # started early (COST) because it is one of the longest.
  add_test(NAME ros_nodes_integration COMMAND wiln_ros_nodes_test)
  set_tests_properties(ros_nodes_integration PROPERTIES LABELS ros TIMEOUT 900 COST 40000)  # > the test's own guards
endif()
