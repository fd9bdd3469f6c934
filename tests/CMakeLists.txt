# Cross-module and end-to-end tests of the splash command (label `integration`).
set(SPLASH_BIN $<TARGET_FILE:splash>)

add_test(NAME cli_help COMMAND ${CMAKE_SOURCE_DIR}/tests/cli_test.sh ${SPLASH_BIN})
set_tests_properties(cli_help PROPERTIES LABELS integration ENVIRONMENT ${SPLASH_TEST_ENV})
