# Closed-loop teach and repeat in the simulator. One CTest entry for the whole executable (not one per test
# as wiln_add_test does): its tests share one teach run, which dominates the cost.
file(GLOB WILN_CLOSED_LOOP_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(wiln_closed_loop_tests ${WILN_CLOSED_LOOP_TESTS})
target_link_libraries(wiln_closed_loop_tests PRIVATE wiln_closed_loop wiln_test_support GTest::gtest
                      GTest::gtest_main wiln_options)
add_test(NAME ClosedLoop COMMAND wiln_closed_loop_tests)
set_tests_properties(ClosedLoop PROPERTIES LABELS closed_loop TIMEOUT 1500 COST 100000  # the longest: start it first
                     ENVIRONMENT "WILN_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
