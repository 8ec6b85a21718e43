file(GLOB WILN_SIM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
wiln_add_test(wiln_sim_tests SOURCES ${WILN_SIM_TESTS} DEPS wiln_sim LABELS sim)
