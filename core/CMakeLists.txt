configure_file(version.cc.in ${CMAKE_BINARY_DIR}/generated/core/version.cc @ONLY)
add_library(splash_core STATIC
  atomic_file.cc calibration_file.cc config_file.cc toml_file.cc hdf5_file.cc logging.cc memory.cc output_folder.cc plot.cc
  option_fields.cc progress.cc provenance.cc
  samples.cc table.cc
  ${CMAKE_BINARY_DIR}/generated/core/version.cc ${SPLASH_GIT_REVISION_CC})
add_dependencies(splash_core splash_git_revision)
target_include_directories(splash_core PUBLIC ${CMAKE_SOURCE_DIR})
target_include_directories(splash_core SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(splash_core
  PUBLIC fmt::fmt tl::expected spdlog::spdlog
  PRIVATE ${HDF5_C_LIBRARIES} tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)
target_link_libraries(splash_core PRIVATE PkgConfig::PLPLOT)

splash_add_module_test(core
  atomic_file_test.cc calibration_file_test.cc config_file_test.cc hdf5_file_test.cc memory_test.cc option_fields_test.cc
  output_folder_test.cc plot_test.cc
  drag_law_test.cc progress_test.cc
  provenance_test.cc samples_test.cc table_test.cc window_gamma_test.cc LIBS ${OpenCV_LIBS})
