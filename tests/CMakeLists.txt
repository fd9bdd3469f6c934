# Cross-module and end-to-end tests of the splash command (label `integration`).
set(SPLASH_BIN $<TARGET_FILE:splash>)

add_test(NAME cli_help COMMAND ${CMAKE_SOURCE_DIR}/tests/cli_test.sh ${SPLASH_BIN})
set_tests_properties(cli_help PROPERTIES LABELS integration ENVIRONMENT ${SPLASH_TEST_ENV})

# Real camera frames against trackpy (skipped when ../shared/data/real is absent).
add_test(NAME real_frames COMMAND ${CMAKE_SOURCE_DIR}/tests/real_frames_test.sh ${SPLASH_BIN}
         ${CMAKE_SOURCE_DIR}/../shared/data/real)
set_tests_properties(real_frames PROPERTIES LABELS integration SKIP_RETURN_CODE 77
                     ENVIRONMENT ${SPLASH_TEST_ENV})

# The bad-input matrix (tests/bad_input/cases.txt: every subcommand, expected exit code and
# message) and the run lifecycle (kill and resume, full disk, rerun into the same folder).
add_test(NAME bad_input COMMAND ${CMAKE_SOURCE_DIR}/tests/bad_input/run.sh ${SPLASH_BIN})
set_tests_properties(bad_input PROPERTIES LABELS "integration;bad_input" ENVIRONMENT ${SPLASH_TEST_ENV})
add_test(NAME run_lifecycle COMMAND ${CMAKE_SOURCE_DIR}/tests/bad_input/lifecycle.sh ${SPLASH_BIN})
set_tests_properties(run_lifecycle PROPERTIES LABELS "integration;bad_input" ENVIRONMENT ${SPLASH_TEST_ENV})

# The module dependency rule (ARCHITECTURE.md) from the includes and the CMake link lines, and a
# self-test that a tree breaking it is caught.
add_test(NAME dependency_rule COMMAND ${CMAKE_SOURCE_DIR}/tests/dependency_rule_test.py ${CMAKE_SOURCE_DIR})
add_test(NAME dependency_rule_self_test COMMAND ${CMAKE_SOURCE_DIR}/tests/dependency_rule_test.py --self-test)
set_tests_properties(dependency_rule dependency_rule_self_test PROPERTIES LABELS unit)
