# Google Benchmark programs (opt-in: -DSPLASH_BUILD_BENCHMARKS=ON). They never pass or fail;
# results go to bench/results/ with the date and machine.
add_executable(gamma_benchmark ${CMAKE_SOURCE_DIR}/compare/gamma_estimator_benchmark.cc)
target_link_libraries(gamma_benchmark PRIVATE splash_compare benchmark::benchmark)
add_executable(renderer_benchmark ${CMAKE_SOURCE_DIR}/synth/renderer_benchmark.cc)
target_link_libraries(renderer_benchmark PRIVATE splash_synth benchmark::benchmark)
add_executable(detector_benchmark ${CMAKE_SOURCE_DIR}/tracking/detector_benchmark.cc)
target_link_libraries(detector_benchmark PRIVATE splash_tracking splash_synth benchmark::benchmark)
add_executable(dem2d_bed_benchmark ${CMAKE_SOURCE_DIR}/sim/dem2d_bed_benchmark.cc)
target_link_libraries(dem2d_bed_benchmark PRIVATE splash_sim)
