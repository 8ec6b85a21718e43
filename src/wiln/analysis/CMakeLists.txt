# Run analysis (report §5, Fig. 11, Table 2): per-sweep series, summaries (summary.json), CSV, the cross-track
# plot and the run table.
file(GLOB WILN_ANALYSIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
wiln_add_module(analysis SOURCES ${WILN_ANALYSIS_SOURCES} DEPS wiln_core wiln_control)
