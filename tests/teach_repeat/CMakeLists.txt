file(GLOB WILN_TEACH_REPEAT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
wiln_add_test(wiln_teach_repeat_tests SOURCES ${WILN_TEACH_REPEAT_TESTS} DEPS wiln_teach_repeat LABELS teach_repeat)
