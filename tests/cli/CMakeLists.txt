morepucks_add_test(test_cli SOURCES test_cli_simulate.cpp LABELS cli)
add_dependencies(test_cli morepucks_cli)
