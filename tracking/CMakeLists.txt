# splash_tracking: the experiment side, frames to tracks to samples (detection, linking, velocity
# fits, the selection, scores against a truth table). Depends on core/ only (ctest dependency_rule);
# its tests render scenes with splash_synth, linked by the test targets alone.
add_library(splash_tracking STATIC
  background.cc detector.cc frame_source.cc oriented_filter.cc linker.cc track_evaluation.cc
  track_pipeline.cc trackpy_comparison.cc trackpy_locate.cc selection.cc velocity_fit.cc)
# The stages of the detector (tracking/detector_stages.h) and of the pipeline
# (tracking/track_stages.h).
target_sources(splash_tracking PRIVATE detector_candidates.cc detector_refine.cc detector_split.cc
  detector_suppress.cc track_output.cc track_run.cc track_setup.cc)
# The linker's grid and assignment (tracking/detection_grid.h, tracking/linker.h).
target_sources(splash_tracking PRIVATE detection_grid.cc linker_assignment.cc)
target_link_libraries(splash_tracking PUBLIC splash_core ${OpenCV_LIBS} PRIVATE GSL::gsl Ceres::ceres Eigen3::Eigen nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
target_include_directories(splash_tracking SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
splash_add_module_test(tracking background_test.cc detector_test.cc linker_test.cc
  selection_test.cc spot_models_test.cc trackpy_comparison_test.cc trackpy_locate_test.cc
  oriented_filter_test.cc track_evaluation_test.cc track_pipeline_test.cc
  LIBS splash_synth GSL::gsl Eigen3::Eigen)
splash_add_validation_test(tracking tracking_accuracy tracking_validation.cc splash_synth)
if(TARGET tracking_test)
  target_sources(tracking_test PRIVATE detection_grid_test.cc detector_stages_test.cc
    detector_streak_test.cc track_pipeline_pixel_test.cc velocity_fit_test.cc)
endif()
