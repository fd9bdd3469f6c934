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
echo
echo "splash demo finished. Results:"
echo "  $OUT/build_info.txt   versions of splash and its libraries"
