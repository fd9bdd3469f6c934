# The Python module `splash` (docs/python.md): a package of Python files over one pybind11
# extension, `splash._splash`, that runs the same subcommands in-process (tools/cli.h).
# Built into ${CMAKE_BINARY_DIR}/python (PYTHONPATH=build/python), installed with cmake --install
# into lib/python3/dist-packages/splash under the prefix.

# Debian's interpreter, whose numpy/pandas/pytest come from apt (a pyenv or venv python earlier
# on PATH lacks them); -DPython3_EXECUTABLE=... chooses another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "splash: no Python module (pybind11-dev and python3-dev not found)")
  return()
endif()
message(STATUS "splash: Python module for ${Python3_EXECUTABLE} (${Python3_VERSION})")

set(SPLASH_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/splash)
pybind11_add_module(_splash MODULE NO_EXTRAS module.cc)
target_link_libraries(_splash PRIVATE splash_cli)
set_target_properties(_splash PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${SPLASH_PYTHON_DIR})

# The package's Python files next to the extension (copied at build time, so that an edit is
# picked up by the next build).
file(GLOB SPLASH_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/splash/*.py)
set(SPLASH_PY_COPIES)
foreach(src ${SPLASH_PY_SOURCES})
  get_filename_component(name ${src} NAME)
  add_custom_command(OUTPUT ${SPLASH_PYTHON_DIR}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy ${src} ${SPLASH_PYTHON_DIR}/${name}
                     DEPENDS ${src})
  list(APPEND SPLASH_PY_COPIES ${SPLASH_PYTHON_DIR}/${name})
endforeach()
add_custom_target(splash_python ALL DEPENDS ${SPLASH_PY_COPIES} _splash)

install(TARGETS _splash LIBRARY DESTINATION lib/python3/dist-packages/splash)
install(FILES ${SPLASH_PY_SOURCES} DESTINATION lib/python3/dist-packages/splash)

if(SPLASH_BUILD_TESTS)
  # The pytest suite (python/tests), in the default run (labels integration and python).
  add_test(NAME python_module
           COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python
                   SPLASH_BIN=$<TARGET_FILE:splash> SPLASH_SOURCE_DIR=${CMAKE_SOURCE_DIR}
                   ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_module PROPERTIES LABELS "integration;python" TIMEOUT 900
                       WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} ENVIRONMENT ${SPLASH_TEST_ENV})
endif()
