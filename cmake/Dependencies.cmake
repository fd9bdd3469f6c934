# Finds every third-party dependency and fails with the Debian package to install.
# tools/install-deps.sh installs all of them.

macro(splash_require pkg debian)
  find_package(${pkg} ${ARGN} QUIET)
  if(NOT ${pkg}_FOUND)
    message(FATAL_ERROR "splash: dependency '${pkg}' not found. Install the Debian package "
                        "'${debian}' (or run tools/install-deps.sh).")
  endif()
endmacro()

splash_require(OpenCV libopencv-dev CONFIG COMPONENTS core imgproc imgcodecs videoio)
splash_require(Eigen3 libeigen3-dev CONFIG)
splash_require(Ceres libceres-dev CONFIG)
splash_require(GSL libgsl-dev)
splash_require(HDF5 libhdf5-dev COMPONENTS C)
splash_require(CLI11 libcli11-dev CONFIG)
splash_require(tomlplusplus libtomlplusplus-dev CONFIG)
splash_require(nlohmann_json nlohmann-json3-dev CONFIG)
splash_require(spdlog libspdlog-dev CONFIG)
splash_require(fmt libfmt-dev CONFIG)
splash_require(tl-expected libexpected-dev CONFIG)
splash_require(OpenMP "libgomp1 (g++)")
splash_require(PkgConfig pkg-config)
# core/plot.cc uses the C API (libplplot).
pkg_check_modules(PLPLOT QUIET IMPORTED_TARGET plplot)
if(NOT PLPLOT_FOUND)
  message(FATAL_ERROR "splash: dependency 'plplot' not found. Install the Debian packages "
                      "'libplplot-dev plplot-driver-cairo' (or run tools/install-deps.sh).")
endif()
if(SPLASH_BUILD_TESTS)
  splash_require(GTest "libgtest-dev libgmock-dev" CONFIG)
endif()
if(SPLASH_BUILD_BENCHMARKS)
  splash_require(benchmark libbenchmark-dev CONFIG)
endif()
