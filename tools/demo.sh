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

# Experiment side, images to gamma: synthetic fine- and coarse-sand recordings (the bundled
# presets, with exact truth) -> splash track -> splash gamma, beside the gamma of the truth.
for sand in fine coarse; do
  "$SPLASH" -q synth --config "data_samples/synth_$sand.toml" --frames 1000 --output-dir "$OUT/$sand/recording" >/dev/null
  "$SPLASH" -q track "$OUT/$sand/recording/frames" --calib "$OUT/$sand/recording/calibration.toml" \
    --overlay 5 --overwrite --output-dir "$OUT/$sand/track" | tee "$OUT/$sand/track_summary.txt"
  "$SPLASH" -q gamma "$OUT/$sand/track/track.h5" --output-dir "$OUT/$sand/gamma" \
    | tee "$OUT/$sand/gamma_summary.txt"
  "$SPLASH" -q gamma "$OUT/$sand/recording/samples_truth.h5" --output-dir "$OUT/$sand/gamma_truth" \
    | tee -a "$OUT/$sand/gamma_summary.txt"
done

# gamma(13d +- 5d) with 95 % intervals and profiles from the bundled PTV-like samples table
# (exact gamma of the generating process: -0.385342 m^2/s^3, see data_samples/README.md).
"$SPLASH" gamma data_samples/ptv_samples_synthetic.h5 --output-dir "$OUT/gamma" | tee "$OUT/gamma_summary.txt"

# Experiment beside simulation (the reference paper's Figure 5, at demo scale): synthetic fine-
# and coarse-sand recordings at three friction velocities each, a demo-scale DEM sweep
# (saltation and bedload, far too short to be steady: every DEM point is flagged and drawn
# hollow), and `splash compare`, which tracks the recordings and writes the report.
CMP="$OUT/compare"
rm -rf "$CMP/recordings"
for spec in fine:0.30 fine:0.38 fine:0.46 coarse:0.45 coarse:0.55 coarse:0.65; do
  sand=${spec%%:*}; u=${spec##*:}
  "$SPLASH" -q synth --config "data_samples/synth_$sand.toml" --frames 600 --u-star "$u" \
    --output-dir "$CMP/recordings/${sand}_u${u/./}" >/dev/null
done
"$SPLASH" -q dem sweep data_samples/dem/sweep_demo.toml --output-dir "$CMP/dem_sweep" \
  | tee "$CMP/dem_sweep_summary.txt"
cp data_samples/campaign_demo.toml "$CMP/campaign.toml"
"$SPLASH" -q compare "$CMP/campaign.toml" --output-dir "$CMP/report" | tee "$CMP/compare_summary.txt"

echo
echo "splash demo finished. Results:"
echo "  $OUT/{fine,coarse}/recording/   synthetic frames, truth.h5, calibration.toml"
echo "  $OUT/{fine,coarse}/track/       track.h5 (detections, tracks, samples), summary.json, overlay/"
echo "  $OUT/{fine,coarse}/gamma/       gamma from the tracked samples (gamma_truth/: from the truth)"
echo "  $OUT/gamma_summary.txt      gamma with intervals (printed above)"
echo "  $OUT/gamma/gamma.json       full result: every interval, SE, count, seed, provenance"
echo "  $OUT/gamma/gamma.h5         the same plus vertical profiles (HDF5)"
echo "  $OUT/gamma/profiles_*.csv   vertical profiles with 95 % intervals"
echo "  $OUT/build_info.txt         versions of splash and its libraries"
echo
echo "The comparison report (DEMO SCALE: the DEM cases are short and flagged; the full-scale sweep is"
echo "  splash dem sweep data_samples/dem/sweep_reference.toml, hours per saltation case):"
echo "  $CMP/report/report.html   open in a browser: every figure and table in one page"
echo "  $CMP/report/gamma_vs_theta.png  gamma(13d +- 5d)/(g~ U) against Theta/Theta_t: one series per"
echo "      sand (tracked synthetic recordings, 95 % time-block intervals) and the DEM (mass- and"
echo "      number-weighted); hollow = DEM case not steady or closure failed"
echo "  $CMP/report/dem_figures/p_coll_vs_theta.png  collisional fraction P^coll of the dissipation,"
echo "      saltation against bedload"
echo "  $CMP/report/dem_figures/s<s>_fig1..4_*.png  the paper's Figures 1-4 (dissipation, heat flux and"
echo "      temperature, velocity and shear ratio, anisotropy and gamma(z)) per regime"
echo "  $CMP/report/compare_points.csv, .h5  the numbers behind every point, with provenance"
