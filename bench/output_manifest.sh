#!/usr/bin/env bash
# Behaviour check for refactorings: runs a fixed set of about 30 splash commands (synth, track with
# --truth and gamma on five presets, the oriented candidates, the real bulk_water frames with and
# without trackpy's candidate rule, gamma, synth-samples, gamma-coverage, dem run, a resumed run on
# 2 threads, dem sweep, dem threshold, compare) and writes OUTDIR/manifest.txt: a hash of every
# HDF5 dataset, CSV body and JSON body, with provenance-like fields (paths, times, git revision,
# configs) left out. Two builds behave the same when their manifests are equal:
#   bench/output_manifest.sh old/bin/splash /tmp/m_old; bench/output_manifest.sh build/bin/splash /tmp/m_new
#   diff /tmp/m_old/manifest.txt /tmp/m_new/manifest.txt
# Usage: bench/output_manifest.sh SPLASH_BINARY OUTDIR (OUTDIR is replaced). A command's exit code
# is logged in OUTDIR/log.txt (some are expected to fail the same way in both). About a minute.
set -uo pipefail
S=$(readlink -f "$1"); O=$(readlink -m "$2"); rm -rf "$O"; mkdir -p "$O"
HERE=$(cd "$(dirname "$0")" && pwd)
cd "$HERE/.."  # data_samples and ../shared
R=../shared/data/real/trackpy_bulk_water
run() { echo "+ $*" >> "$O/log.txt"; "$@" >> "$O/stdout.txt" 2>> "$O/stderr.txt"; echo "rc=$?" >> "$O/log.txt"; }
for p in fast:300 disc:80 fine:300 coarse:200 dense:100; do
  n=${p%%:*}; f=${p##*:}
  run $S -q synth --config data_samples/synth_$n.toml --frames $f --seed 11 --output-dir $O/$n/rec
  run $S -q track $O/$n/rec/frames --calib $O/$n/rec/calibration.toml --truth $O/$n/rec/truth.h5 --output-dir $O/$n/track
  run $S -q gamma $O/$n/track/track.h5 --output-dir $O/$n/gamma
done
run $S -q track $O/fast/rec/frames --calib $O/fast/rec/calibration.toml --oriented 40 --output-dir $O/fast/track_or
run $S -q track $R/frames --config data_samples/track_bulk_water.toml -o $O/bulk --reference $R/trackpy_trajectories.csv
run $S -q track $R/frames --config data_samples/track_bulk_water_trackpy.toml -o $O/bulk_tp
run $S -q gamma data_samples/ptv_samples_synthetic.h5 --output-dir $O/gamma_bundled
run $S -q synth-samples -o $O/ss.h5 --seed 3
run $S -q gamma-coverage --replications 20 -o $O/cov.md --seed 3
run $S -q dem run --config data_samples/dem/quick_bedload.toml --output-dir $O/dem_quick
run $S -q dem sweep data_samples/dem/sweep_demo.toml --output-dir $O/dem_sweep
run $S -q dem threshold --config data_samples/dem/quick_bedload.toml --ladder 0.3,0.26,0.22 --rung-spinup 10 --rung-averaging 20 --length-x 60 --output-dir $O/dem_thr
run $S -q dem run --config data_samples/dem/quick_bedload.toml --output-dir $O/dem_resume --max-steps 3000
run $S -q dem run --resume $O/dem_resume --threads 2
C=$O/cmp
for spec in fine:0.30 fine:0.38 fine:0.46 coarse:0.45 coarse:0.55 coarse:0.65; do
  sand=${spec%%:*}; u=${spec##*:}
  run $S -q synth --config data_samples/synth_$sand.toml --frames 150 --u-star $u --output-dir $C/recordings/${sand}_u${u/./}
done
mkdir -p $C; cp -r $O/dem_sweep $C/dem_sweep
cp data_samples/campaign_demo.toml $C/campaign.toml
run $S -q compare $C/campaign.toml --output-dir $C/report
/usr/bin/python3 "$HERE/output_manifest.py" "$O" > "$O/manifest.txt"
