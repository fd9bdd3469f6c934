add_library(splash_tools_lib STATIC option_binder.cc)
target_link_libraries(splash_tools_lib PUBLIC splash_core CLI11::CLI11)

# The subcommands and their dispatch (tools/cli.h), linked by the executable and the Python
# module (python/).
add_library(splash_cli STATIC cli.cc cmd_compare.cc cmd_dem.cc cmd_gamma.cc cmd_gamma_coverage.cc
  cmd_info.cc cmd_synth.cc cmd_synth_samples.cc cmd_track.cc)
target_link_libraries(splash_cli PUBLIC splash_tools_lib splash_compare splash_tracking splash_synth splash_sim
  nlohmann_json::nlohmann_json Ceres::ceres Eigen3::Eigen ${OpenCV_LIBS} GSL::gsl OpenMP::OpenMP_CXX)
target_include_directories(splash_cli SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})

add_executable(splash main.cc)
target_link_libraries(splash PRIVATE splash_cli)
set_target_properties(splash PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

if(SPLASH_BUILD_TESTS)
  add_executable(tools_test option_binder_test.cc)
  target_link_libraries(tools_test PRIVATE splash_tools_lib GTest::gmock_main)
  gtest_discover_tests(tools_test PROPERTIES LABELS unit ENVIRONMENT ${SPLASH_TEST_ENV}
                       DISCOVERY_TIMEOUT 60)
endif()
install(TARGETS splash RUNTIME DESTINATION bin)
