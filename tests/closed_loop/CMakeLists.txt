# Closed-loop teach and repeat in the simulator. One CTest entry for the whole executable (not one per test
# as wiln_add_test does): its tests share one teach run, which dominates the cost.
file(GLOB WILN_CLOSED_LOOP_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
list(REMOVE_ITEM WILN_CLOSED_LOOP_TESTS ${CMAKE_CURRENT_SOURCE_DIR}/test_closed_loop_long.cpp)
add_executable(wiln_closed_loop_tests ${WILN_CLOSED_LOOP_TESTS})
target_link_libraries(wiln_closed_loop_tests PRIVATE wiln_closed_loop wiln_test_support GTest::gtest
                      GTest::gtest_main wiln_options)
add_test(NAME ClosedLoop COMMAND wiln_closed_loop_tests)
set_tests_properties(ClosedLoop PROPERTIES LABELS closed_loop TIMEOUT 1500 COST 100000  # long: start it early
                     ENVIRONMENT "WILN_SOURCE_DIR=${PROJECT_SOURCE_DIR}")

# The 200 m closed loop (reduced world, one-core profile): an executable of its own, so that CTest runs it beside
# the other (each dominates its core for minutes).
add_executable(wiln_closed_loop_long_tests test_closed_loop_long.cpp)
target_link_libraries(wiln_closed_loop_long_tests PRIVATE wiln_closed_loop wiln_test_support GTest::gtest
                      GTest::gtest_main wiln_options)
add_test(NAME ClosedLoopLong COMMAND wiln_closed_loop_long_tests)
set_tests_properties(ClosedLoopLong PROPERTIES LABELS closed_loop TIMEOUT 1500 COST 200000  # the longest: start it first
                     ENVIRONMENT "WILN_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
