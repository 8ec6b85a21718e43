wiln_add_module(core
  SOURCES error.cpp point_cloud.cpp transform.cpp config.cpp statistics.cpp reference_path.cpp
  DEPS Eigen3::Eigen yaml-cpp)
# File readers and writers (io/): one source per format.
file(GLOB WILN_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp)
target_sources(wiln_core PRIVATE ${WILN_IO_SOURCES})
