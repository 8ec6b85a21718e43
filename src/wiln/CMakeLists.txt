add_subdirectory(core)
add_subdirectory(registration)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/prior/CMakeLists.txt)
  add_subdirectory(prior)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sim/CMakeLists.txt)
  add_subdirectory(sim)
endif()

# The whole core library: every module, no ROS, no CLI.
add_library(wiln INTERFACE)
target_link_libraries(wiln INTERFACE wiln_core wiln_registration
  $<TARGET_NAME_IF_EXISTS:wiln_prior> $<TARGET_NAME_IF_EXISTS:wiln_sim>)
