include(GoogleTest)
add_library(wiln_test_support STATIC support/test_support.cpp)
target_include_directories(wiln_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(wiln_test_support PUBLIC GTest::gtest wiln_core PRIVATE wiln_options)
target_compile_definitions(wiln_test_support PRIVATE WILN_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")

# One folder per module; each holds a CMakeLists.txt that calls wiln_add_test().
file(GLOB WILN_TEST_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${WILN_TEST_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# The installed package: `cmake --install`, then another project builds against it with find_package(wiln).
add_test(NAME InstallAndFindPackage
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/check_install.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(InstallAndFindPackage PROPERTIES LABELS install TIMEOUT 600)
