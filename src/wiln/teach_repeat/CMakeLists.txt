# Teach and repeat (report §3.4–3.6, Fig. 6): the per-sweep pipeline — prior → deskew → ICP against the local
# map → (teach) map update, voxel manager, reference path; (repeat) path following — independent of where the
# sensor streams come from (the simulator in closed loop, a recording, ROS).
file(GLOB WILN_TEACH_REPEAT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
wiln_add_module(teach_repeat SOURCES ${WILN_TEACH_REPEAT_SOURCES}
  DEPS wiln_core wiln_registration wiln_prior
  $<TARGET_NAME_IF_EXISTS:wiln_store> $<TARGET_NAME_IF_EXISTS:wiln_mapping> $<TARGET_NAME_IF_EXISTS:wiln_control>)
