# Map database (report §3.3–3.4, issue 4): named maps of cells, reference trajectories and metadata in one
# SQLite file (WAL), cells as checksummed zlib blobs. See docs/store.md.
file(GLOB WILN_STORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
wiln_add_module(store SOURCES ${WILN_STORE_SOURCES} DEPS wiln_core SQLite::SQLite3 ZLIB::ZLIB TBB::tbb)
