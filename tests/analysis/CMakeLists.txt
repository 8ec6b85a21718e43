file(GLOB WILN_ANALYSIS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
wiln_add_test(wiln_analysis_tests SOURCES ${WILN_ANALYSIS_TESTS} DEPS wiln_analysis LABELS analysis)
