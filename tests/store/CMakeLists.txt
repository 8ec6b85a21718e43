# Map database tests. wiln_store_writer is a helper the crash tests start (fork + exec) and kill with SIGKILL.
add_executable(wiln_store_writer store_writer.cpp)
target_link_libraries(wiln_store_writer PRIVATE wiln_store wiln_options)

file(GLOB WILN_STORE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
# fuzz/fuzz_cell.cpp: the cell decoder's fuzz harness, called by test_cell_corpus.cpp on the corpus.
wiln_add_test(wiln_store_tests SOURCES ${WILN_STORE_TESTS} ${PROJECT_SOURCE_DIR}/fuzz/fuzz_cell.cpp
              DEPS wiln_store SQLite::SQLite3 ZLIB::ZLIB LABELS store)
add_dependencies(wiln_store_tests wiln_store_writer)
target_compile_definitions(wiln_store_tests PRIVATE WILN_STORE_WRITER="$<TARGET_FILE:wiln_store_writer>")
target_include_directories(wiln_store_tests PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)

# `wiln map` end to end (tests/cli/test_cli_map.cpp). Built here, with the store library and the writer
# helper it needs, unless tests/cli/CMakeLists.txt already compiles it into wiln_cli_tests.
set(WILN_MAP_CLI_TEST ${PROJECT_SOURCE_DIR}/tests/cli/test_cli_map.cpp)
set(cli_sources "")
if(TARGET wiln_cli_tests)
  get_target_property(cli_sources wiln_cli_tests SOURCES)
endif()
if(EXISTS ${WILN_MAP_CLI_TEST} AND NOT "${cli_sources}" MATCHES "test_cli_map.cpp")
  wiln_add_test(wiln_store_cli_tests SOURCES ${WILN_MAP_CLI_TEST} DEPS wiln_store SQLite::SQLite3 wiln_core
                LABELS cli)
  add_dependencies(wiln_store_cli_tests wiln_cli wiln_store_writer)
  target_compile_definitions(wiln_store_cli_tests PRIVATE WILN_BINARY="$<TARGET_FILE:wiln_cli>"
                             WILN_STORE_WRITER="$<TARGET_FILE:wiln_store_writer>")
endif()
