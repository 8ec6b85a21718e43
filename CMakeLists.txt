cmake_minimum_required(VERSION 3.25)
project(wiln VERSION 0.1.0 LANGUAGES CXX)

# wiln: Weather-Invariant Lidar-based Navigation (teach and repeat). The core library is split into one
# static library per module (src/wiln/<module>); the `wiln` target is the whole core. A module links only
# modules listed before it: core · registration · prior · store · mapping · control · teach_repeat ·
# analysis, and sim (core only, so that it can judge the rest).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(WILN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(WILN_BUILD_BENCH "Build Google Benchmark benchmarks" ON)
option(WILN_BUILD_FUZZ "Build libFuzzer harnesses (needs clang)" OFF)
option(WILN_BUILD_BASELINES "Build the PCL / Open3D side-by-side benchmark (not in CI)" OFF)
option(WILN_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(WILN_NATIVE "Optimize for this machine's CPU (-march=native)" OFF)
option(WILN_WITH_ROS "Build the ROS 1 adapters (ros/) when the Debian ROS 1 packages are found" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(WilnModule)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nanoflann REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)

add_subdirectory(src/wiln)
# ROS 1 adapters: only when the ROS packages are found (sets WILN_ROS_FOUND; docs/ros.md).
set(WILN_ROS_FOUND OFF)
if(WILN_WITH_ROS)
  add_subdirectory(ros)
else()
  message(STATUS "wiln: ROS 1 adapters disabled (WILN_WITH_ROS=OFF); building without ROS support")
endif()
add_subdirectory(apps)

# Installation: the `wiln` program, the shipped configuration, the core library's headers and static libraries,
# and a CMake package so that other projects use `find_package(wiln)` and link wiln::wiln (or one module,
# e.g. wiln::registration). The ROS adapters are not part of the package: they are this repository's nodes.
include(CMakePackageConfigHelpers)
install(TARGETS wiln_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/wiln/config FILES_MATCHING PATTERN "*.yaml")
install(EXPORT wilnTargets NAMESPACE wiln:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/wiln)
configure_package_config_file(cmake/wilnConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/wilnConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/wiln)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/wilnConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/wilnConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/wilnConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/wiln)

if(WILN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(WILN_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(WILN_BUILD_BASELINES)
  add_subdirectory(bench/baselines)
endif()
if(WILN_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
