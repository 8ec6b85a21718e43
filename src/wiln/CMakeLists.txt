add_subdirectory(core)
add_subdirectory(registration)
# Modules in dependency order: each depends only on modules listed before it (sim: on core alone).
foreach(module prior store mapping control teach_repeat analysis sim closed_loop)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

# The whole core library: every module, no ROS, no CLI.
add_library(wiln INTERFACE)
target_link_libraries(wiln INTERFACE wiln_core wiln_registration
  $<TARGET_NAME_IF_EXISTS:wiln_prior> $<TARGET_NAME_IF_EXISTS:wiln_store>
  $<TARGET_NAME_IF_EXISTS:wiln_mapping> $<TARGET_NAME_IF_EXISTS:wiln_control>
  $<TARGET_NAME_IF_EXISTS:wiln_teach_repeat> $<TARGET_NAME_IF_EXISTS:wiln_analysis>
  $<TARGET_NAME_IF_EXISTS:wiln_sim> $<TARGET_NAME_IF_EXISTS:wiln_closed_loop>)
