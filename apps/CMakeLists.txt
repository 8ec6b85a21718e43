find_package(CLI11 REQUIRED)
# The command-line program `wiln`: one source file per subcommand (apps/wiln/cmd_*.cpp).
file(GLOB WILN_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/wiln/*.cpp)
add_executable(wiln_cli ${WILN_CLI_SOURCES})
set_target_properties(wiln_cli PROPERTIES OUTPUT_NAME wiln RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(wiln_cli PRIVATE wiln CLI11::CLI11 wiln_options)
