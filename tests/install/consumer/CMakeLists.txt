# A project outside wiln using the installed package: what `find_package(wiln)` promises (tests/install).
cmake_minimum_required(VERSION 3.25)
project(wiln_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(wiln 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE wiln::wiln)
