# splash_sim: no sources yet (see sim/README.md); an interface library so that tools/ and
# tests link the final set of modules from the start.
add_library(splash_sim INTERFACE)
target_link_libraries(splash_sim INTERFACE splash_core)
