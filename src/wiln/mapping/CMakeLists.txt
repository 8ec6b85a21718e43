# Large-scale mapping (report §3.3–3.4; ALGORITHMS.md §2–5): the local map with incremental normals, the
# dynamic-point filter, the voxel manager moving cells between RAM and the map database, background ICP
# reference snapshots, and offline map building. See docs/mapping.md.
file(GLOB WILN_MAPPING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT TARGET wiln_store)
  # The database adapter needs the store library; the rest (in-memory cell storage) does not.
  list(FILTER WILN_MAPPING_SOURCES EXCLUDE REGEX "(database_cell_storage|offline)\\.cpp$")
endif()
wiln_add_module(mapping SOURCES ${WILN_MAPPING_SOURCES}
  DEPS wiln_core wiln_registration wiln_store Threads::Threads TBB::tbb)
