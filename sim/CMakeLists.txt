# splash_sim: the 2D DEM + 1D mixing-length fluid (docs/model.md) and its runs, sweeps and
# threshold studies; every model piece pinned by analytic tests (sim/README.md).
add_library(splash_sim STATIC bed_surface.cc checkpoint.cc contact.cc contact_batch.cc dem_system.cc drag.cc
  dem_figures.cc dem_output.cc energy_balance.cc fluid_column.cc fluid_coupling.cc plane_stress.cc run_case.cc
  steady_state.cc sweep.cc threshold.cc transport_checkpoint.cc transport_options.cc transport_run.cc
  transport_summary.cc)
target_link_libraries(splash_sim PUBLIC splash_core PRIVATE GSL::gsl OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json
  tomlplusplus::tomlplusplus)
splash_add_module_test(sim contact_test.cc contact_batch_test.cc dem_system_test.cc drag_test.cc fluid_column_test.cc
  energy_balance_test.cc fluid_coupling_test.cc steady_state_test.cc sweep_test.cc threshold_test.cc
  transport_run_test.cc bed_surface_test.cc checkpoint_test.cc plane_stress_test.cc transport_summary_test.cc)
splash_add_validation_test(sim energy_closure_study sim_validation.cc)
