add_library(splash_compare STATIC
  block_length.cc campaign.cc comparison.cc comparison_report.cc coverage_study.cc dem_cases.cc gamma_estimator.cc gamma_options.cc gamma_report.cc
  profiles.cc ratio_bootstrap.cc selection_weights.cc synthetic_samples.cc)
target_link_libraries(splash_compare PUBLIC splash_core PRIVATE splash_sim GSL::gsl Eigen3::Eigen OpenMP::OpenMP_CXX tomlplusplus::tomlplusplus
  nlohmann_json::nlohmann_json)
target_include_directories(splash_compare SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})

splash_add_module_test(compare
  block_length_test.cc comparison_test.cc gamma_estimator_test.cc profiles_test.cc ratio_bootstrap_test.cc
  selection_weights_test.cc synthetic_samples_test.cc dem_cases_test.cc LIBS GSL::gsl splash_sim splash_tracking)
splash_add_validation_test(compare gamma_coverage_study coverage_study_validation.cc)
splash_add_validation_test(compare tracking_selection selection_validation.cc splash_tracking
  splash_synth)
