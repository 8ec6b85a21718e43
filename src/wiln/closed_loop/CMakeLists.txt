# Closed loop in the simulator (issue 6): the teach_repeat pipeline driven by the boreal-forest simulator in
# lock-step, with ground truth, writing run folders. Sits above both (sim must not depend on what it judges).
file(GLOB WILN_CLOSED_LOOP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
wiln_add_module(closed_loop SOURCES ${WILN_CLOSED_LOOP_SOURCES}
  DEPS wiln_teach_repeat wiln_analysis wiln_sim)
