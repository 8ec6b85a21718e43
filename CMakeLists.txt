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
