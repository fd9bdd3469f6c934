#!/usr/bin/env bash
# splash track on real camera frames against trackpy's output on them: the trackpy walkthrough's
# bulk_water (../shared/data/real/trackpy_bulk_water, not part of the repository). Skipped (exit
# 77) with a message when that folder is absent. The floors are below this build's figures
# (bench/results/2026-12-21-tracking-real.md) by a margin, so that they catch a regression, not
# noise. Usage: real_frames_test.sh PATH/TO/splash SHARED_REAL_DIR
set -u
SPLASH="$1"
REAL="$2/trackpy_bulk_water"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
if [ ! -d "$REAL/frames" ] || [ ! -f "$REAL/trackpy_trajectories.csv" ]; then
  echo "skipped: $REAL (the shared real frames) is not here"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if ! "$SPLASH" track "$REAL/frames" --config "$ROOT/data_samples/track_bulk_water.toml" \
    -o "$tmp/out" --reference "$REAL/trackpy_trajectories.csv" >"$tmp/log" 2>&1; then
  echo "FAIL: splash track on bulk_water"; cat "$tmp/log"; exit 1
fi
cat "$tmp/log"
python3 - "$tmp/out/trackpy_comparison.json" "$tmp/out/summary.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
s = json.load(open(sys.argv[2]))
checks = [
    ("recall of trackpy's features above its 20th mass percentile", c["recall_above_p20_mass"], 0.88, 1),
    ("precision against trackpy's features", c["precision"], 0.85, 1),
    ("detections per frame / trackpy's", c["count_ratio_mean"], 0.75, 1.15),
    ("sub-pixel parts in [0.25, 0.75) (no pixel locking)", c["subpixel_middle_fraction"], 0.47, 0.53),
    ("splash links inside trackpy's trajectories", c["links_in_trackpy"], 0.99, 1),
    ("trackpy trajectories followed end to end by one track", c["trajectories_one_track"], 0.5, 1),
]
bad = 0
for what, v, lo, hi in checks:
    ok = lo <= v <= hi
    bad += not ok
    print(("ok" if ok else "FAIL") + f": {what}: {v:.4f} (want [{lo}, {hi}])")
for k, want in [("units", "pixel"), ("background", "bandpass"), ("motion", "nearest")]:
    if s[k] != want:
        print(f"FAIL: summary {k} = {s[k]}, want {want}"); bad += 1
if s["streaks"]["on"]:
    print("FAIL: streak fits on for round tracers"); bad += 1
sys.exit(1 if bad else 0)
PY
first=$?

# trackpy's own candidates (detect.candidates = "trackpy"): the same features as trackpy,
# refined by splash's fits.
if ! "$SPLASH" track "$REAL/frames" --config "$ROOT/data_samples/track_bulk_water_trackpy.toml" \
    -o "$tmp/tp" --reference "$REAL/trackpy_trajectories.csv" >"$tmp/log_tp" 2>&1; then
  echo "FAIL: splash track --candidates trackpy on bulk_water"; cat "$tmp/log_tp"; exit 1
fi
cat "$tmp/log_tp"
python3 - "$tmp/tp/trackpy_comparison.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
checks = [
    ("recall of trackpy's features above its 20th mass percentile", c["recall_above_p20_mass"], 0.96, 1),
    ("precision against trackpy's features", c["precision"], 0.90, 1),
    ("detections per frame / trackpy's", c["count_ratio_mean"], 0.95, 1.05),
    ("worst frame's detections / trackpy's", c["count_ratio_worst"], 0.93, 1.07),
    ("sub-pixel parts in [0.25, 0.75) (no pixel locking)", c["subpixel_middle_fraction"], 0.47, 0.53),
    ("splash links inside trackpy's trajectories", c["links_in_trackpy"], 0.98, 1),
    ("trackpy trajectories whole in one track", c["trajectories_whole"], 0.6, 1),
]
bad = 0
for what, v, lo, hi in checks:
    ok = lo <= v <= hi
    bad += not ok
    print(("ok" if ok else "FAIL") + f": candidates = trackpy: {what}: {v:.4f} (want [{lo}, {hi}])")
sys.exit(1 if bad else 0)
PY
second=$?
[ "$first" -eq 0 ] && [ "$second" -eq 0 ]
