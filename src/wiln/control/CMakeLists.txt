# Path following (report §3.4–3.5; ALGORITHMS.md §7–8): the teach-side reference path recorder, the repeat-side
# reference path (projection, Frenet quantities, curvature) and the orthogonal-exponential controller.
file(GLOB WILN_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
wiln_add_module(control SOURCES ${WILN_CONTROL_SOURCES} DEPS wiln_core)
