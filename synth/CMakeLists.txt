# splash_synth: synthetic recordings with exact truth (`splash synth`, `splash synth --from-dem`):
# the scene of saltating grains, their flight, the camera's renderer and the files of
# docs/formats/synth.md. Depends on core/ only (ctest dependency_rule); tracking/ uses it in its tests.
add_library(splash_synth STATIC
  dem_render.cc dem_render_stages.cc grain_flight.cc renderer.cc saltation_scene.cc scene_options.cc synth.cc synth_io.cc)
target_link_libraries(splash_synth PUBLIC splash_core ${OpenCV_LIBS} PRIVATE GSL::gsl)
target_include_directories(splash_synth SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
splash_add_module_test(synth dem_render_test.cc grain_flight_test.cc renderer_test.cc
  saltation_scene_test.cc scene_options_test.cc synth_test.cc LIBS GSL::gsl)
