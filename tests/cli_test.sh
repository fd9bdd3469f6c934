#!/usr/bin/env bash
# End-to-end checks of the splash command line: help, version, exit codes, config errors.
# Usage: cli_test.sh PATH/TO/splash
set -u
SPLASH="$1"
fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

expect_rc() {  # expect_rc RC description command...
  local want=$1 what=$2; shift 2
  "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  if [ "$rc" -ne "$want" ]; then
    echo "FAIL: $what: exit $rc, expected $want"; cat "$tmp/out" "$tmp/err"; fail=1
  else
    echo "ok: $what"
  fi
}
expect_text() {  # expect_text FILE PATTERN description
  if ! grep -q -- "$2" "$1"; then echo "FAIL: $3: '$2' not in output"; cat "$1"; fail=1; fi
}

expect_rc 0 "splash --help" "$SPLASH" --help
expect_text "$tmp/out" "info" "--help lists subcommands"
expect_rc 0 "splash --version" "$SPLASH" --version
expect_text "$tmp/out" "splash [0-9]" "--version prints the version"
expect_rc 2 "no subcommand is a usage error" "$SPLASH"
expect_rc 2 "unknown subcommand is a usage error" "$SPLASH" frobnicate
expect_rc 2 "unknown flag is a usage error" "$SPLASH" info --no-such-flag

# Every registered subcommand answers --help with exit 0.
subs=$("$SPLASH" --help | awk '/^Subcommands:/{on=1; next} on && NF {print $1}')
[ -n "$subs" ] || { echo "FAIL: no subcommands found in --help"; fail=1; }
for s in $subs; do expect_rc 0 "splash $s --help" "$SPLASH" "$s" --help; done

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
SAMPLES="$ROOT/data_samples/ptv_samples_synthetic.h5"

# Configuration errors: an unknown key gives exit 2 and names the line, for every subcommand
# that takes --config (subcommands with a required input get the bundled samples).
for s in $subs; do
  "$SPLASH" "$s" --help | grep -q -- "--config" || continue
  args=()
  [ "$s" = gamma ] && args=("$SAMPLES" -o "$tmp/unused")
  [ "$s" = track ] && args=("$tmp" --calib "$tmp/none.toml" -o "$tmp/unused")
  printf 'no_such_key = 1\n' > "$tmp/unknown.toml"
  expect_rc 2 "splash $s: unknown config key" "$SPLASH" "$s" "${args[@]}" --config "$tmp/unknown.toml"
  expect_text "$tmp/err" "unknown.toml:1: unknown key 'no_such_key'" "$s names key and line"
  expect_rc 2 "splash $s: missing config file" "$SPLASH" "$s" "${args[@]}" --config "$tmp/none.toml"
done
# splash gamma: end to end on the bundled samples, and its error paths.
expect_rc 0 "splash gamma on bundled samples" "$SPLASH" -q gamma "$SAMPLES" --resamples 1999 -o "$tmp/g"
expect_text "$tmp/out" "ptv_samples_synthetic" "gamma prints a summary row"
for f in gamma.json gamma.h5 profiles_ptv_samples_synthetic.csv; do
  [ -s "$tmp/g/$f" ] || { echo "FAIL: gamma did not write $f"; fail=1; }
done
expect_text "$tmp/g/gamma.json" '"git_revision"' "gamma.json carries provenance"
expect_rc 0 "splash gamma with the example config" "$SPLASH" -q gamma "$SAMPLES" --config "$ROOT/data_samples/gamma.toml" --resamples 1999 -o "$tmp/g2"
"$SPLASH" -q synth-samples --seed 7 -o "$tmp/other_samples.h5" >/dev/null
expect_rc 0 "splash gamma pools two files" "$SPLASH" -q gamma "$SAMPLES" "$tmp/other_samples.h5" --resamples 1999 -o "$tmp/g3"
expect_text "$tmp/out" "pooled" "pooled row printed"
expect_rc 2 "gamma: bad window" "$SPLASH" gamma "$SAMPLES" --window 18:8 -o "$tmp/g4"
expect_text "$tmp/err" "z_lo < z_hi" "bad window is named"
expect_rc 2 "gamma: bad weights" "$SPLASH" gamma "$SAMPLES" --weights volume -o "$tmp/g4"
expect_rc 2 "gamma: too few resamples" "$SPLASH" gamma "$SAMPLES" --resamples 10 -o "$tmp/g4"
printf '[gamma]\nwindow = 8\n' > "$tmp/wrongtype.toml"
expect_rc 2 "gamma: wrong type in config" "$SPLASH" gamma "$SAMPLES" --config "$tmp/wrongtype.toml" -o "$tmp/g4"
expect_text "$tmp/err" "wrongtype.toml:2: key 'gamma.window' must be a string" "wrong type names key and line"
printf 'particle,frame,t,x,z,vx,vz\n0,0,0,0,0.002,1,0.1\n' > "$tmp/nocal.csv"
expect_rc 1 "gamma: samples without calibration" "$SPLASH" gamma "$tmp/nocal.csv" -o "$tmp/g4"
expect_text "$tmp/err" "nocal.csv: no '# calibration:' line" "missing calibration is named"
echo "not hdf5" > "$tmp/corrupt.h5"
expect_rc 1 "gamma: corrupt samples file" "$SPLASH" gamma "$tmp/corrupt.h5" -o "$tmp/g4"
expect_text "$tmp/err" "corrupt.h5: not an HDF5 file" "corrupt file is named"
[ ! -e "$tmp/g4/gamma.json" ] || { echo "FAIL: failed runs left output"; fail=1; }

# splash synth: every preset renders; bad parameters give exit 2 naming the field.
for preset in fine coarse dense fast disc; do
  expect_rc 0 "synth preset $preset" "$SPLASH" -q synth --config "$ROOT/data_samples/synth_$preset.toml" --frames 3 --width 128 --height 96 --bed-row 90 -o "$tmp/synth_$preset"
  for f in truth.h5 truth.csv samples_truth.h5 calibration.toml; do
    [ -s "$tmp/synth_$preset/$f" ] || { echo "FAIL: synth $preset did not write $f"; fail=1; }
  done
done
[ -s "$tmp/synth_coarse/frames/frame_000002.tif" ] || { echo "FAIL: coarse preset writes TIFF"; fail=1; }
expect_rc 0 "synth multipage TIFF and video" "$SPLASH" -q synth --frames 3 --width 64 --height 64 --bed-row 60 --grains 20 --multipage-tiff --video -o "$tmp/synth_multi"
[ -s "$tmp/synth_multi/frames.tif" ] && [ -s "$tmp/synth_multi/frames.avi" ] || { echo "FAIL: multipage/video missing"; fail=1; }
expect_rc 0 "gamma on synth truth samples" "$SPLASH" -q gamma "$tmp/synth_dense/samples_truth.h5" --resamples 1999 -o "$tmp/synth_gamma"
expect_rc 2 "synth: negative frame rate" "$SPLASH" synth --frame-rate -5 -o "$tmp/bad"
expect_text "$tmp/err" "camera.frame_rate_hz must be > 0" "negative frame rate is named"
expect_rc 2 "synth: sheet thinner than zero" "$SPLASH" synth --sheet-sigma -0.001 -o "$tmp/bad"
expect_text "$tmp/err" "optics.sheet_sigma_m must be > 0" "negative sheet is named"
expect_rc 2 "synth: bed row outside the image" "$SPLASH" synth --bed-row 900 -o "$tmp/bad"
expect_text "$tmp/err" "camera.bed_row_px" "bed row is named"
[ ! -e "$tmp/bad" ] || { echo "FAIL: invalid synth left output"; fail=1; }

# splash track: synth -> track -> gamma end to end, and its error paths.
"$SPLASH" -q synth --config "$ROOT/data_samples/synth_fine.toml" --frames 40 --width 256 --height 160 --bed-row 150 -o "$tmp/rec" >/dev/null
expect_rc 0 "track a synthetic recording" "$SPLASH" -q track "$tmp/rec/frames" --calib "$tmp/rec/calibration.toml" --csv --overlay 2 -o "$tmp/trk"
for f in track.h5 summary.json detections.csv tracks.csv samples.csv overlay/overlay_000001.png; do
  [ -s "$tmp/trk/$f" ] || { echo "FAIL: track did not write $f"; fail=1; }
done
expect_rc 0 "gamma on tracked samples" "$SPLASH" -q gamma "$tmp/trk/track.h5" --resamples 1999 -o "$tmp/trk_gamma"
# A folder that holds a run is refused (nothing of it touched); --overwrite removes its files
# first (the CSVs and overlays of the first run do not survive a run without them).
cp "$tmp/trk/track.h5" "$tmp/track_first.h5"
expect_rc 2 "track into a folder holding a run" "$SPLASH" -q track "$tmp/rec/frames" --calib "$tmp/rec/calibration.toml" -o "$tmp/trk"
expect_text "$tmp/err" "holds an earlier run" "the earlier run is named"
cmp -s "$tmp/trk/track.h5" "$tmp/track_first.h5" || { echo "FAIL: refused rerun changed track.h5"; fail=1; }
mkdir -p "$tmp/trk2" && cp -r "$tmp/trk/." "$tmp/trk2/"
expect_rc 0 "track --overwrite" "$SPLASH" -q track "$tmp/rec/frames" --calib "$tmp/rec/calibration.toml" --overwrite -o "$tmp/trk2"
for f in detections.csv tracks.csv samples.csv overlay; do
  [ ! -e "$tmp/trk2/$f" ] || { echo "FAIL: --overwrite left the earlier run's $f"; fail=1; }
done
expect_rc 0 "gamma on track's samples.csv" "$SPLASH" -q gamma "$tmp/trk/samples.csv" --resamples 1999 -o "$tmp/trk_gamma_csv"
# Pixel mode: no --calib tracks in pixels; the track.h5 has no samples, and gamma says why.
expect_rc 0 "track in pixel mode" "$SPLASH" track "$tmp/rec/frames" --threads 1 -o "$tmp/trk_px"
expect_text "$tmp/out" "pixel mode" "pixel mode is reported"
expect_text "$tmp/trk_px/summary.json" '"units": "pixel"' "pixel mode is in the summary"
expect_rc 1 "gamma of a pixel-mode track" "$SPLASH" gamma "$tmp/trk_px/track.h5" -o "$tmp/px_gamma"
expect_text "$tmp/err" "pixel mode" "gamma names pixel mode"
expect_rc 2 "track: bad motion model" "$SPLASH" track "$tmp/rec/frames" --motion brownian -o "$tmp/t_bad"
expect_text "$tmp/err" "link.motion" "bad motion model is named"
expect_rc 2 "track: bad background" "$SPLASH" track "$tmp/rec/frames" --background mean -o "$tmp/t_bad"
expect_text "$tmp/err" "background.mode" "bad background is named"
expect_rc 2 "track: --truth needs --calib" "$SPLASH" track "$tmp/rec/frames" --truth "$tmp/rec/truth.h5" -o "$tmp/t_bad"
expect_rc 0 "track --suggest without --output-dir" "$SPLASH" track "$tmp/rec/frames" --calib "$tmp/rec/calibration.toml" --suggest
expect_text "$tmp/out" "polarity" "--suggest reports the polarity"
# --truth scores the tracking against the recording's truth: the printed purity is a number in
# [95, 100] on this easy recording (tracking/track_evaluation.h computes it; tested there).
expect_rc 0 "track --truth" "$SPLASH" -q track "$tmp/rec/frames" --calib "$tmp/rec/calibration.toml" --truth "$tmp/rec/truth.h5" -o "$tmp/trk_truth"
python3 - "$tmp/out" <<'PY' || { echo "FAIL: track --truth: no purity in [95, 100] printed"; cat "$tmp/out"; fail=1; }
import re, sys
m = re.search(r"link purity ([0-9.]+) %.*completeness of the in-sheet grain-frames ([0-9.]+) %", open(sys.argv[1]).read())
sys.exit(0 if m and 95 <= float(m.group(1)) <= 100 and 0 < float(m.group(2)) <= 100 else 1)
PY
expect_rc 1 "track --truth: missing truth file" "$SPLASH" track "$tmp/rec/frames" --calib "$tmp/rec/calibration.toml" --truth "$tmp/nothere.h5" -o "$tmp/trk_truth2"
expect_text "$tmp/err" "nothere.h5" "missing truth file is named"
expect_rc 2 "track: --first beyond the last frame" "$SPLASH" track "$tmp/rec/frames" --first 100 -o "$tmp/t_first"
expect_text "$tmp/err" "input.first = 100 is beyond the last frame (40 frames" "--first beyond the end is named"
mkdir -p "$tmp/nofr"
expect_rc 2 "track: empty folder" "$SPLASH" track "$tmp/nofr" --calib "$tmp/rec/calibration.toml" -o "$tmp/t2"
expect_text "$tmp/err" "no image files found" "empty folder is named"
grep -v pixel_size_m "$tmp/rec/calibration.toml" > "$tmp/nopx.toml"
expect_rc 2 "track: calibration without pixel size" "$SPLASH" track "$tmp/rec/frames" --calib "$tmp/nopx.toml" -o "$tmp/t2"
expect_text "$tmp/err" "required key calibration.pixel_size_m is missing" "missing field is named"
cp -r "$tmp/rec/frames" "$tmp/badfr"
head -c 100 "$tmp/rec/frames/frame_000005.png" > "$tmp/badfr/frame_000005.png"
expect_rc 1 "track: truncated frame" "$SPLASH" track "$tmp/badfr" --calib "$tmp/rec/calibration.toml" -o "$tmp/t3"
expect_text "$tmp/err" "frame_000005.png: unreadable or truncated" "truncated frame is named"
[ ! -e "$tmp/t3/track.h5" ] || { echo "FAIL: failed track left track.h5"; fail=1; }
expect_rc 0 "track: --skip-bad" "$SPLASH" -q track "$tmp/badfr" --calib "$tmp/rec/calibration.toml" --skip-bad -o "$tmp/t4"
expect_text "$tmp/t4/summary.json" '"skipped_frames": 1' "skipped frame is counted"

# synth-samples: deterministic for a seed (bit-identical tables).
"$SPLASH" -q synth-samples --tracks 50 --frames 400 --seed 3 -o "$tmp/a.csv" >/dev/null
"$SPLASH" -q synth-samples --tracks 50 --frames 400 --seed 3 -o "$tmp/b.csv" >/dev/null
if ! diff <(grep -v '^#' "$tmp/a.csv") <(grep -v '^#' "$tmp/b.csv") >/dev/null; then
  echo "FAIL: synth-samples not deterministic"; fail=1
fi

# dem run: a quick bedload run end to end, interrupted + resumed = uninterrupted, bad input.
src=$(cd "$(dirname "$0")/.." && pwd)
quick=(--config "$src/data_samples/dem/quick_bedload.toml" --spinup 20 --averaging 20)
expect_rc 0 "dem run: quick bedload" "$SPLASH" -q dem run "${quick[@]}" --output-dir "$tmp/d1"
expect_text "$tmp/out" "steady state:" "dem run prints the steady-state tests"
expect_text "$tmp/out" "method of planes" "dem run prints the momentum closure"
for f in dem.h5 summary.json dem.pvd checkpoint.bin config.toml; do
  [ -s "$tmp/d1/$f" ] || { echo "FAIL: dem run did not write $f"; fail=1; }
done
expect_rc 0 "dem run: stop early with a checkpoint" "$SPLASH" -q dem run "${quick[@]}" --output-dir "$tmp/d2" --max-steps 20000
expect_text "$tmp/out" "resume" "an interrupted run says how to resume"
expect_rc 0 "dem run --resume (on two threads)" "$SPLASH" -q dem run --resume "$tmp/d2" --threads 2
if ! diff <(grep -v -E '"(created_utc|command_line|host)"' "$tmp/d1/summary.json") \
          <(grep -v -E '"(created_utc|command_line|host)"' "$tmp/d2/summary.json") >/dev/null; then
  echo "FAIL: resumed dem run differs from the uninterrupted one"; fail=1
else
  echo "ok: resumed dem run (two threads) equals the uninterrupted one (one)"
fi
expect_rc 2 "dem run: existing run needs --resume" "$SPLASH" -q dem run "${quick[@]}" --output-dir "$tmp/d1"
expect_rc 2 "dem run: s <= 1" "$SPLASH" -q dem run "${quick[@]}" --s 1 --output-dir "$tmp/d3"
expect_text "$tmp/err" "flow.s" "s <= 1 names the field"
expect_rc 2 "dem run: Theta <= 0" "$SPLASH" -q dem run "${quick[@]}" --theta -0.1 --output-dir "$tmp/d3"
expect_text "$tmp/err" "flow.theta" "Theta <= 0 names the field"
expect_rc 2 "dem run: L_x of two grains" "$SPLASH" -q dem run "${quick[@]}" --length-x 2 --output-dir "$tmp/d3"
expect_text "$tmp/err" "domain.length_x" "small L_x names the field"
expect_rc 2 "dem run: dt above the stability limit" "$SPLASH" -q dem run "${quick[@]}" --dt 0.1 --output-dir "$tmp/d3"
expect_text "$tmp/err" "time.dt" "large dt names the field"
# A run killed at an arbitrary moment (after its first checkpoint) resumes to the end.
"$SPLASH" -q dem run --config "$src/data_samples/dem/quick_bedload.toml" --spinup 20 --averaging 60 --checkpoint-interval 5 --output-dir "$tmp/d4" >/dev/null 2>&1 &
pid=$!
for _ in $(seq 1 600); do [ -s "$tmp/d4/checkpoint.bin" ] && break; sleep 0.1; done
sleep 0.3
kill -9 "$pid" 2>/dev/null; wait "$pid" 2>/dev/null
[ -s "$tmp/d4/dem.h5" ] || { echo "FAIL: a killed run left no readable dem.h5"; fail=1; }
expect_rc 0 "dem run: a killed run resumes" "$SPLASH" -q dem run --resume "$tmp/d4"
[ -s "$tmp/d4/summary.json" ] || { echo "FAIL: resumed killed run has no summary"; fail=1; }
printf 'garbage' | dd of="$tmp/d2/checkpoint.bin" bs=1 seek=100 conv=notrunc 2>/dev/null
expect_rc 1 "dem run: corrupted checkpoint is not loaded" "$SPLASH" -q dem run --resume "$tmp/d2"
expect_text "$tmp/err" "corrupted checkpoint" "corrupted checkpoint is named"

# dem sweep: two cases at once, a rerun skips them, the summary has one row per case.
cat > "$tmp/sweep.toml" <<EOT
base = "$src/data_samples/dem/quick_bedload.toml"
[set]
"time.spinup_time" = 10
"time.averaging_time" = 20
[grid]
"flow.theta_ratio" = [1.5, 2]
EOT
expect_rc 0 "dem sweep --list" "$SPLASH" -q dem sweep "$tmp/sweep.toml" --output-dir "$tmp/sw" --list
expect_text "$tmp/out" "theta_ratio1.5 *pending" "dem sweep --list shows the pending cases"
expect_rc 0 "dem sweep: two cases" "$SPLASH" -q dem sweep "$tmp/sweep.toml" --output-dir "$tmp/sw" --jobs 2 --resamples 1999
expect_text "$tmp/out" "theta_ratio2 " "dem sweep prints the summary table"
[ "$(grep -vc '^#' "$tmp/sw/sweep_summary.csv")" -eq 3 ] || { echo "FAIL: sweep_summary.csv should hold a header and 2 rows"; cat "$tmp/sw/sweep_summary.csv"; fail=1; }
[ -s "$tmp/sw/sweep_summary.h5" ] || { echo "FAIL: no sweep_summary.h5"; fail=1; }
for f in p_coll_vs_theta.png s2_fig1_dissipation.png s2_fig4_anisotropy.svg; do
  [ -s "$tmp/sw/figures/$f" ] || { echo "FAIL: dem sweep did not draw figures/$f"; fail=1; }
done
[ -s "$tmp/d1/figures/fig2_heat_flux.png" ] || { echo "FAIL: dem run did not draw its figures"; fail=1; }
grep -q "flow.theta_ratio\|theta_ratio = 1.5" "$tmp/sw/theta_ratio1.5/config.toml" || { echo "FAIL: case config lacks its theta_ratio"; fail=1; }
expect_rc 0 "dem sweep: rerun skips finished cases" "$SPLASH" dem sweep "$tmp/sweep.toml" --output-dir "$tmp/sw" --resamples 1999
expect_text "$tmp/err" "finished already, skipped" "dem sweep rerun skips"
expect_rc 2 "dem sweep: task index out of range" "$SPLASH" -q dem sweep "$tmp/sweep.toml" --output-dir "$tmp/sw" --task-index 5
expect_text "$tmp/err" "out of range" "dem sweep names the bad task index"
printf '[grid]\n"flow.s" = [1]\n' > "$tmp/badsweep.toml"
expect_rc 2 "dem sweep: an impossible case is refused before running" "$SPLASH" -q dem sweep "$tmp/badsweep.toml" --output-dir "$tmp/sw2"
expect_text "$tmp/err" "flow.s" "dem sweep names the bad key"

# dem threshold: a descending ladder on the quick bedload box ends in a dead rung, and the
# extrapolated Theta_t lies between 0.05 and the first rung (0.24).
# The quick box (L_x = 24 d) has a few grains in flight per rung: --min-flying 0 lets it be
# fitted (a test of the machinery, not a threshold); the default refuses it below.
expect_rc 0 "dem threshold: quick bedload ladder" "$SPLASH" -q dem threshold --config "$src/data_samples/dem/quick_bedload.toml" --output-dir "$tmp/thr" --spinup 20 --averaging 30 --rung-spinup 10 --ratios 2,1.5,1.2,0.9,0.6,0.3 --min-flying 0
expect_text "$tmp/out" "DEAD" "dem threshold reports the rung that died out"
python3 -c "import json,sys; j=json.load(open('$tmp/thr/threshold.json')); sys.exit(0 if 0.05 < j['theta_t'] < 0.24 and j['highest_dead_theta'] > 0 else 1)" || { echo "FAIL: threshold.json: Theta_t outside (0.05, 0.24) or no dead rung"; cat "$tmp/thr/threshold.json"; fail=1; }
[ -s "$tmp/thr/threshold.png" ] && [ -s "$tmp/thr/threshold_rungs.csv" ] || { echo "FAIL: dem threshold wrote no figure or rungs table"; fail=1; }
# --refit: the finished ladder refitted (all rungs, M_moving) without running; the rungs table
# is kept as the ladder wrote it; a folder without a ladder is refused naming the file.
cp "$tmp/thr/threshold_rungs.csv" "$tmp/thr_rungs_before.csv"
# model.md 5.4 revision 2: rungs with N_fly < 10 are left out; none left: an error naming the L_x.
expect_rc 1 "dem threshold --refit with too few grains in flight" "$SPLASH" -q dem threshold --s 2 --output-dir "$tmp/thr" --refit
expect_text "$tmp/err" "grains in flight (N_fly)" "dem threshold names the grains in flight"
expect_text "$tmp/err" "a box of L_x >=" "dem threshold names the box that would do"
expect_rc 0 "dem threshold --refit" "$SPLASH" -q dem threshold --s 2 --output-dir "$tmp/thr" --refit --fit M_moving --fit-rungs 0 --min-flying 0
python3 -c "import json,sys; j=json.load(open('$tmp/thr/threshold.json')); f=j['fit']; sys.exit(0 if f['refit_of_a_finished_ladder'] and f['load'] == 'M_moving' and f['lowest_rungs_option'] == 0 else 1)" || { echo "FAIL: dem threshold --refit: threshold.json does not record the refit"; fail=1; }
cmp -s "$tmp/thr/threshold_rungs.csv" "$tmp/thr_rungs_before.csv" || { echo "FAIL: dem threshold --refit rewrote the rungs table"; fail=1; }
mkdir -p "$tmp/thr_empty"
expect_rc 2 "dem threshold --refit without a ladder" "$SPLASH" -q dem threshold --s 2 --output-dir "$tmp/thr_empty" --refit
expect_text "$tmp/err" "threshold_rungs.csv" "dem threshold --refit names the missing table"
expect_rc 2 "dem threshold: ladder must descend" "$SPLASH" -q dem threshold --config "$src/data_samples/dem/quick_bedload.toml" --output-dir "$tmp/thr2" --ratios 1,2,3
expect_text "$tmp/err" "descend" "dem threshold names the bad ladder"
# synth --from-dem (the closed loop): a hand-made dimensionless DEM-like samples table
# (ballistic hops in the 6-20 d band, s = 2000, periodic box 200 d) is rendered every 2nd DEM frame,
# tracked and fed to gamma; the quick bedload run (no grains 6-20 d), an SI file and a bad stride
# are refused.
python3 - > "$tmp/dem_like.csv" <<'EOF'
import random
random.seed(5)
s, L, fr = 2000.0, 200.0, 0.4
rows = []
for pid in range(1, 61):
    t0, vz0 = random.uniform(-450, 350), random.uniform(0.08, 0.125)
    vx, x0 = random.uniform(0.15, 0.45), random.uniform(0, L)
    for f in range(200):
        t = f / fr; tau = t - t0
        z = 5 + vz0 * tau - tau * tau / (2 * s)
        if 6 <= z <= 20:
            rows.append((pid, f, t, (x0 + vx * t) % L, z, vx, vz0 - tau / s, 0.5236))
rows.sort(key=lambda r: (r[1], r[0]))
print("# calibration: unit_system=dimensionless,d=1,rho_p=1,rho_f=%r,g=%r,frame_rate=%r" % (1 / s, 1 / (s - 1), fr))
print("# units: particle=1,frame=frame,t=d/U,x=d,z=d,vx=U,vz=U,mass=rho_p d^3")
print("particle,frame,t,x,z,vx,vz,mass")
for r in rows:
    print("%d,%d,%r,%r,%r,%r,%r,%r" % r)
EOF
fromdem=(--d 230e-6 --pixel-size 40e-6 --width 256 --height 128 --bed-row 122 --box-length 200)
expect_rc 0 "synth --from-dem renders a DEM samples table" "$SPLASH" -q synth --from-dem "$tmp/dem_like.csv" --frame-stride 2 "${fromdem[@]}" -o "$tmp/fromdem"
expect_text "$tmp/out" "wrote 100 frames (1846.75 Hz" "synth --from-dem: stride 2 halves the DEM frame rate"
expect_text "$tmp/out" "DEM gamma(13d +- 5d) = [0-9.e+-]* m^2/s^3" "synth --from-dem prints the DEM's own gamma"
for f in calibration.toml truth.h5 truth.csv samples_truth.h5 frames/frame_000099.png; do
  [ -s "$tmp/fromdem/$f" ] || { echo "FAIL: synth --from-dem did not write $f"; fail=1; }
done
[ ! -e "$tmp/fromdem/frames/frame_000100.png" ] || { echo "FAIL: synth --from-dem wrote too many frames"; fail=1; }
expect_rc 0 "track the DEM rendering" "$SPLASH" -q track "$tmp/fromdem/frames" --calib "$tmp/fromdem/calibration.toml" -o "$tmp/fromdem_trk"
expect_rc 0 "gamma on the tracked DEM rendering" "$SPLASH" -q gamma "$tmp/fromdem_trk/track.h5" --resamples 1999 -o "$tmp/fromdem_g"
expect_rc 1 "synth --from-dem: quick bedload run has no samples 6-20 d" "$SPLASH" -q synth --from-dem "$tmp/d1/samples.h5" "${fromdem[@]}" -o "$tmp/fromdem_bed"
expect_text "$tmp/err" "no samples" "synth --from-dem says the DEM file holds no samples"
expect_rc 1 "synth --from-dem: an SI samples file is not a DEM run" "$SPLASH" -q synth --from-dem "$SAMPLES" "${fromdem[@]}" -o "$tmp/fromdem_si"
expect_text "$tmp/err" "unit_system" "synth --from-dem names the unit system"
expect_rc 2 "synth --from-dem: frame stride 0" "$SPLASH" -q synth --from-dem "$tmp/dem_like.csv" --frame-stride 0 "${fromdem[@]}" -o "$tmp/fromdem_bad"
expect_text "$tmp/err" "frame_stride" "synth --from-dem names the bad stride"
[ ! -e "$tmp/fromdem_bad" ] && [ ! -e "$tmp/fromdem_si" ] || { echo "FAIL: refused synth --from-dem left output"; fail=1; }
# Closed loop, small scale: a short saltation DEM run rendered as the camera sees it,
# tracked, and gamma(13d +- 5d) from the tracked grains compared with the DEM's own: the tracked
# dimensionless gamma must lie inside the DEM's 95 % interval (time-block, or trajectory when the
# short run has 3 or fewer time blocks).
expect_rc 0 "closed loop: saltation DEM run" "$SPLASH" -q dem run --s 2000 --theta-ratio 3 --length-x 100 --spinup 500 --averaging 1500 --paraview=false --threads 1 --output-dir "$tmp/cl_dem"
expect_rc 0 "closed loop: render the DEM grains" "$SPLASH" -q synth --from-dem "$tmp/cl_dem/samples.h5" --d 230e-6 --frame-stride 4 --box-length 100 --output-dir "$tmp/cl_rec"
expect_rc 0 "closed loop: track the rendering" "$SPLASH" -q track "$tmp/cl_rec/frames" --calib "$tmp/cl_rec/calibration.toml" --output-dir "$tmp/cl_track"
expect_rc 0 "closed loop: gamma of the tracked grains" "$SPLASH" -q gamma "$tmp/cl_track/track.h5" --output-dir "$tmp/cl_g"
expect_rc 0 "closed loop: gamma of the DEM samples" "$SPLASH" -q gamma "$tmp/cl_dem/samples.h5" --output-dir "$tmp/cl_gd"
python3 - "$tmp/cl_g/gamma.json" "$tmp/cl_gd/gamma.json" <<'PY' || { echo "FAIL: closed loop: tracked gamma outside the DEM interval"; fail=1; }
import json, sys
t = json.load(open(sys.argv[1]))["runs"][0]
d = json.load(open(sys.argv[2]))["runs"][0]
iv = d["intervals"]["time_block_bootstrap_t"] or d["intervals"]["trajectory_bootstrap_t"]
k = d["gamma_dimensionless"] / d["gamma"]
lo, hi = sorted((iv["lo"] * k, iv["hi"] * k))
g = t["gamma_dimensionless"]
print(f"closed loop: tracked gamma* = {g:.4g}, DEM gamma* = {d['gamma_dimensionless']:.4g} [{lo:.4g}, {hi:.4g}]")
sys.exit(0 if lo <= g <= hi else 1)
PY
exit $fail
