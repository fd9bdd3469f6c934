#!/usr/bin/env bash
# The README's test command: installs missing dependencies, builds (Release, warnings as errors)
# and runs every default test (labels unit and integration). Exits non-zero on any failure.
# Environment: BUILD_DIR (default build), SPLASH_CTEST_LABELS (default "unit|integration"; use
# "validation" for the long statistical checks), JOBS (default: number of cores).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DSPLASH_WERROR=ON >/dev/null
cmake --build "$BUILD_DIR" -j "$JOBS"
ctest --test-dir "$BUILD_DIR" -L "${SPLASH_CTEST_LABELS:-unit|integration}" -j "$JOBS" \
  --output-on-failure --timeout 900
