file(GLOB WILN_REGISTRATION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
wiln_add_test(wiln_registration_tests SOURCES ${WILN_REGISTRATION_TESTS} scenes.cpp DEPS wiln_registration LABELS registration)
