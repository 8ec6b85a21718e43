# wiln_sim: the boreal-forest simulator (issue 5). Depends on wiln_core only, so it can judge the
# localization and mapping modules without sharing their code. Ray casting: Intel Embree 3 (libembree-dev).
# zlib: deflate and CRC-32 for the world's PNG top view (png.cpp).
find_package(embree 3 REQUIRED)
find_package(ZLIB REQUIRED)
file(GLOB WILN_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
wiln_add_module(sim SOURCES ${WILN_SIM_SOURCES} DEPS wiln_core embree TBB::tbb ZLIB::ZLIB)
# GCC 12 at -O3 reports a false -Wrestrict inside std::string::assign(const char*) for paths.cpp's path names
# (a known GCC 12 false positive, gone in GCC 13); it moves from line to line with inlining, so it is silenced
# for this file only.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/paths.cpp PROPERTIES COMPILE_OPTIONS -Wno-restrict)
endif()
