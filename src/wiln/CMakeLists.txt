add_subdirectory(core)
add_subdirectory(registration)
# Modules in dependency order: each depends only on modules listed before it (sim: on core alone).
foreach(module prior store mapping control teach_repeat analysis sim closed_loop)
  add_subdirectory(${module})
endforeach()

# The whole core library: every module, no ROS, no CLI (wiln::wiln when installed).
add_library(wiln INTERFACE)
target_link_libraries(wiln INTERFACE wiln_core wiln_registration wiln_prior wiln_store wiln_mapping wiln_control
  wiln_teach_repeat wiln_analysis wiln_sim wiln_closed_loop)
install(TARGETS wiln EXPORT wilnTargets)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/wiln
        FILES_MATCHING PATTERN "*.hpp")
