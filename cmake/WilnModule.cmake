include(GNUInstallDirs)

# Shared compile settings for every wiln target.
add_library(wiln_options INTERFACE)
target_compile_options(wiln_options INTERFACE -Wall -Wextra -Wpedantic)
if(WILN_NATIVE)
  target_compile_options(wiln_options INTERFACE -march=native)
endif()
if(WILN_SANITIZE)
  target_compile_options(wiln_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                -fno-sanitize-recover=undefined)
  target_link_options(wiln_options INTERFACE -fsanitize=address,undefined)
endif()

# wiln_add_module(<name> SOURCES ... DEPS ...): a static library wiln_<name> from src/wiln/<name>.
function(wiln_add_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS" ${ARGN})
  add_library(wiln_${name} STATIC ${M_SOURCES})
  add_library(wiln::${name} ALIAS wiln_${name})
  target_include_directories(wiln_${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
                                                $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  # wiln_options carries warnings and sanitizer flags: this build's business, not an installed user's.
  target_link_libraries(wiln_${name} PUBLIC ${M_DEPS} PRIVATE $<BUILD_INTERFACE:wiln_options>)
  set_target_properties(wiln_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${name})
  # Installed as wiln::<name> through find_package(wiln) (cmake/wilnConfig.cmake.in).
  install(TARGETS wiln_${name} EXPORT wilnTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

# wiln_add_test(<name> SOURCES ... DEPS ... [LABELS ...]): one GoogleTest executable, tests discovered by CTest.
function(wiln_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_DEPS} wiln_test_support GTest::gtest GTest::gtest_main wiln_options)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}"
                       ENVIRONMENT "WILN_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()
