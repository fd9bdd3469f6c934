# splash_tracking: no sources yet (see tracking/README.md); an interface library so that tools/ and
# tests link the final set of modules from the start.
add_library(splash_tracking INTERFACE)
target_link_libraries(splash_tracking INTERFACE splash_core)
