#!/usr/bin/env bash
# The README's first command: installs missing dependencies, builds splash in Release and runs
# the main job on the bundled data in data_samples/, then prints where the results are.
# Environment: BUILD_DIR (default build), OUT (default demo_output).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
BUILD_DIR=${BUILD_DIR:-build}
OUT=${OUT:-demo_output}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)" --target splash
SPLASH="$BUILD_DIR/bin/splash"
mkdir -p "$OUT"

"$SPLASH" info > "$OUT/build_info.txt"

# gamma(13d +- 5d) with 95 % intervals and profiles from the bundled PTV-like samples table
# (exact gamma of the generating process: -0.385342 m^2/s^3, see data_samples/README.md).
"$SPLASH" gamma data_samples/ptv_samples_synthetic.h5 --output-dir "$OUT/gamma" | tee "$OUT/gamma_summary.txt"

echo
echo "splash demo finished. Results:"
echo "  $OUT/gamma_summary.txt      gamma with intervals (printed above)"
echo "  $OUT/gamma/gamma.json       full result: every interval, SE, count, seed, provenance"
echo "  $OUT/gamma/gamma.h5         the same plus vertical profiles (HDF5)"
echo "  $OUT/gamma/profiles_*.csv   vertical profiles with 95 % intervals"
echo "  $OUT/build_info.txt         versions of splash and its libraries"
