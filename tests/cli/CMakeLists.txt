# End-to-end tests of the `wiln` program (exit codes, messages, JSON).
wiln_add_test(wiln_cli_tests SOURCES test_cli_register.cpp test_cli_prior.cpp DEPS wiln_core LABELS cli)
add_dependencies(wiln_cli_tests wiln_cli)
target_compile_definitions(wiln_cli_tests PRIVATE WILN_BINARY="$<TARGET_FILE:wiln_cli>")

# `wiln map build` (scans + TUM poses → a map in the database).
if(TARGET wiln_mapping AND TARGET wiln_store)
  wiln_add_test(wiln_cli_map_build_tests SOURCES test_cli_map_build.cpp DEPS wiln_store wiln_core LABELS cli)
  add_dependencies(wiln_cli_map_build_tests wiln_cli)
  target_compile_definitions(wiln_cli_map_build_tests PRIVATE WILN_BINARY="$<TARGET_FILE:wiln_cli>")
endif()
