# End-to-end tests of the `wiln` program (exit codes, messages, JSON).
wiln_add_test(wiln_cli_tests SOURCES test_cli_register.cpp test_cli_prior.cpp DEPS wiln_core LABELS cli)
add_dependencies(wiln_cli_tests wiln_cli)
target_compile_definitions(wiln_cli_tests PRIVATE WILN_BINARY="$<TARGET_FILE:wiln_cli>")

# `wiln map build` (scans + TUM poses → a map in the database).
if(TARGET wiln_mapping AND TARGET wiln_store)
  wiln_add_test(wiln_cli_map_build_tests SOURCES test_cli_map_build.cpp DEPS wiln_store wiln_core LABELS cli)
  add_dependencies(wiln_cli_map_build_tests wiln_cli)
  target_compile_definitions(wiln_cli_map_build_tests PRIVATE WILN_BINARY="$<TARGET_FILE:wiln_cli>")
endif()

# `wiln teach|localize --recording|--bag` (replays of recorded drives through the pipeline). One CTest entry for
# the whole executable: its tests share one recorded teach, which dominates the cost.
if(TARGET wiln_closed_loop)
  add_executable(wiln_cli_replay_tests test_cli_replay.cpp)
  target_link_libraries(wiln_cli_replay_tests PRIVATE wiln_core yaml-cpp wiln_test_support GTest::gtest
                        GTest::gtest_main wiln_options)
  add_dependencies(wiln_cli_replay_tests wiln_cli)
  target_compile_definitions(wiln_cli_replay_tests PRIVATE WILN_BINARY="$<TARGET_FILE:wiln_cli>")
  if(TARGET wiln_ros_bag)
    target_compile_definitions(wiln_cli_replay_tests PRIVATE WILN_HAVE_ROS_BAG=1)
  endif()
  add_test(NAME CliReplay COMMAND wiln_cli_replay_tests)
  set_tests_properties(CliReplay PROPERTIES LABELS cli TIMEOUT 900 COST 50000
                       ENVIRONMENT "WILN_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
