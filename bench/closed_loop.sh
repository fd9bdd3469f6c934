#!/usr/bin/env bash
# Closed loop at full scale (issue 8): the grains of a finished saltation DEM run (its
# samples.h5, grains 6-20 d above the bed) are rendered as a camera would see them
# (`splash synth --from-dem`), tracked (`splash track`) and fed to `splash gamma`; the tracked
# gamma(13d +- 5d) is compared with the DEM's own from its samples, both dimensionless.
#
#   bench/closed_loop.sh DEM_RUN_DIR OUT_DIR [BOX_LENGTH_D] [FRAME_STRIDE] [SPLASH]
#
# Camera: d = 230 um, 60 um pixels (a grain ~3.8 px across, as the fine-sand preset), 1024 x 256
# px (61 mm of the box, 267 d), bed row 240. Writes OUT_DIR/closed_loop.md with the numbers and
# the commands; exit 1 when the tracked value lies outside the DEM's 95 % interval.
set -euo pipefail
run=${1:?DEM run directory}
out=${2:?output directory}
box=${3:-0}
stride=${4:-4}
splash=${5:-build/bin/splash}
mkdir -p "$out"
cam=(--d 230e-6 --pixel-size 60e-6 --width 1024 --height 256 --bed-row 240)
t0=$(date +%s)
"$splash" -q synth --from-dem "$run/samples.h5" "${cam[@]}" --frame-stride "$stride" \
  --box-length "$box" --output-dir "$out/rec"
t1=$(date +%s)
"$splash" -q track "$out/rec/frames" --calib "$out/rec/calibration.toml" --overwrite --output-dir "$out/trk"
t2=$(date +%s)
"$splash" -q gamma "$out/trk/track.h5" --output-dir "$out/g_tracked"
"$splash" -q gamma "$run/samples.h5" --output-dir "$out/g_dem"
"$splash" -q gamma "$out/rec/samples_truth.h5" --output-dir "$out/g_truth"
t3=$(date +%s)
python3 - "$out" "$run" "$box" "$stride" "$((t1 - t0))" "$((t2 - t1))" "$((t3 - t2))" <<'PY'
import json, sys
out, run, box, stride, t_synth, t_track, t_gamma = sys.argv[1:]
def load(name):
    return json.load(open(f"{out}/{name}/gamma.json"))["runs"][0]
def interval(r):
    iv = r["intervals"]["time_block_bootstrap_t"] or r["intervals"]["trajectory_bootstrap_t"]
    k = r["gamma_dimensionless"] / r["gamma"]
    return sorted((iv["lo"] * k, iv["hi"] * k))
d, t, tr = load("g_dem"), load("g_tracked"), load("g_truth")
lo, hi = interval(d)
tlo, thi = interval(t)
ok = lo <= t["gamma_dimensionless"] <= hi
lines = [
    f"# Closed loop at full scale: {run}",
    "",
    f"`bench/closed_loop.sh {run} {out} {box} {stride}` (camera: d = 230 um, 60 um/px, 1024 x 256 px).",
    "",
    "| samples | n in the 8-18 d window | gamma* = gamma / (g~ sqrt((s-1) g d)) | 95 % interval |",
    "|---|---|---|---|",
    f"| DEM (samples.h5, every grain 6-20 d) | {d['counts']['samples']} ({d['counts']['tracks']} tracks, {d['counts']['blocks']} blocks) | {d['gamma_dimensionless']:.4g} | [{lo:.4g}, {hi:.4g}] |",
    f"| rendered grains in view (truth) | {tr['counts']['samples']} ({tr['counts']['tracks']} tracks, {tr['counts']['blocks']} blocks) | {tr['gamma_dimensionless']:.4g} | [{interval(tr)[0]:.4g}, {interval(tr)[1]:.4g}] |",
    f"| tracked from the images | {t['counts']['samples']} ({t['counts']['tracks']} tracks, {t['counts']['blocks']} blocks) | {t['gamma_dimensionless']:.4g} | [{tlo:.4g}, {thi:.4g}] |",
    "",
    f"Tracked value inside the DEM's interval: **{'yes' if ok else 'no'}**. Wall times: synth {t_synth} s, "
    f"track {t_track} s, the three gamma runs {t_gamma} s.",
]
open(f"{out}/closed_loop.md", "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
sys.exit(0 if ok else 1)
PY
