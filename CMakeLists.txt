cmake_minimum_required(VERSION 3.25)
project(splash VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SPLASH_WERROR "Treat warnings as errors (CI)" OFF)
option(SPLASH_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(SPLASH_BUILD_TESTS "Build unit and integration tests" ON)
option(SPLASH_BUILD_BENCHMARKS "Build Google Benchmark programs" OFF)
option(SPLASH_PYTHON "Build the Python module (python/) where pybind11 and Python are found" ON)
# Not under the sanitizers: an ASan extension cannot be loaded by an uninstrumented interpreter.
if(SPLASH_SANITIZE)
  set(SPLASH_PYTHON OFF)
endif()
# The libraries also go into the Python extension, a shared object.
if(SPLASH_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

add_compile_options(-Wall -Wextra)
if(SPLASH_WERROR)
  add_compile_options(-Werror)
endif()
if(SPLASH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/Dependencies.cmake)
include(cmake/GitRevision.cmake)

if(SPLASH_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
endif()

# Tests run side by side (ctest -j): OpenMP threads that spin while waiting at a barrier then
# fight over the cores, and a threaded test can run many times slower than alone. Passive
# waiting makes sharing the cores harmless.
set(SPLASH_TEST_ENV "OMP_WAIT_POLICY=PASSIVE")

# splash_add_module_test(<module> <sources...> [LIBS <libs...>]): one test binary per module,
# label `unit`.
function(splash_add_module_test module)
  if(NOT SPLASH_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${module}_test ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${module}_test PRIVATE splash_${module} GTest::gmock_main ${ARG_LIBS})
  gtest_discover_tests(${module}_test PROPERTIES LABELS unit ENVIRONMENT ${SPLASH_TEST_ENV}
                       DISCOVERY_TIMEOUT 60 WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endfunction()

# splash_add_validation_test(<module> <test name> <source>): a long statistical check, label
# `validation` (not in the default run).
# One executable per validation source: <module>_validation for the first of a module (the name
# the bench notes cite), <module>_<name> for any further one. Extra arguments: libraries.
function(splash_add_validation_test module name source)
  if(NOT SPLASH_BUILD_TESTS)
    return()
  endif()
  set(exe ${module}_validation)
  if(TARGET ${exe})
    set(exe ${module}_${name})
  endif()
  add_executable(${exe} ${source})
  target_link_libraries(${exe} PRIVATE splash_${module} ${ARGN} GTest::gtest_main)
  add_test(NAME ${name} COMMAND ${exe})
  set_tests_properties(${name} PROPERTIES LABELS validation TIMEOUT 3600
                                         ENVIRONMENT ${SPLASH_TEST_ENV})
endfunction()

add_subdirectory(core)
add_subdirectory(synth)
add_subdirectory(tracking)
add_subdirectory(sim)
add_subdirectory(compare)
add_subdirectory(tools)
if(SPLASH_PYTHON)
  add_subdirectory(python)
endif()
if(SPLASH_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(SPLASH_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
