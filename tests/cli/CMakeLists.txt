# End-to-end tests of the `wiln` program (exit codes, messages, JSON).
wiln_add_test(wiln_cli_tests SOURCES test_cli_register.cpp test_cli_prior.cpp DEPS wiln_core LABELS cli)
add_dependencies(wiln_cli_tests wiln_cli)
target_compile_definitions(wiln_cli_tests PRIVATE WILN_BINARY="$<TARGET_FILE:wiln_cli>")
