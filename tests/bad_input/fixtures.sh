#!/usr/bin/env bash
# Builds the inputs of the bad-input matrix (cases.txt) in folder $1 with splash $2: a small
# synthetic recording and corrupted copies of it, samples tables with one defect each, broken
# calibration, TOML, sweep and campaign files, and a DEM run folder with a checkpoint. Only
# splash, coreutils, sed and awk: no Python.
set -euo pipefail
D="$1"; S="$2"
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
mkdir -p "$D"; cd "$D"

# A recording: 8 frames, also as a multipage TIFF and an MJPG video.
"$S" -q synth --frames 8 --width 128 --height 96 --bed-row 90 --grains 400 --multipage-tiff \
  --video -o rec >/dev/null
for f in tif avi; do
  n=$(stat -c %s "rec/frames.$f"); head -c $((n / 2)) "rec/frames.$f" > "half.$f"
done
cp -r rec/frames frames_corrupt; echo "not a png" > frames_corrupt/frame_000003.png
cp -r rec/frames frames_trunc
n=$(stat -c %s frames_trunc/frame_000003.png); head -c $((n / 2)) rec/frames/frame_000003.png > frames_trunc/frame_000003.png
"$S" -q synth --frames 2 --width 160 --height 96 --bed-row 90 --grains 400 -o wide >/dev/null
cp -r rec/frames frames_sizes; cp wide/frames/frame_000001.png frames_sizes/frame_000005.png
mkdir -p empty_dir notimages; echo hello > notimages/readme.txt
: > empty.png; echo "garbage" > garbage.avi

# Calibrations with one defect each.
cal=rec/calibration.toml
for k in pixel_size_m frame_rate_hz exposure_s d_m rho_p rho_f g; do
  grep -v "^$k *=" "$cal" > "cal_no_$k.toml"
done
sed 's/^exposure_s *=.*/exposure_s = 0.5/' "$cal" > cal_long_exposure.toml
grep -v '^bed_tilt *=' "$cal" > cal_no_tilt.toml
printf "[detect]\nsplit_evidence = -1\n" > neg_evidence.toml
sed 's/^pixel_size_m *=.*/pixel_size_m = -1e-5/' "$cal" > cal_negative_pixel.toml
sed 's/^rho_p *=.*/rho_p = 1.0/' "$cal" > cal_light_grains.toml
sed 's/^frame_rate_hz *=.*/frame_rate_hz = "fast"/' "$cal" > cal_wrong_type.toml
{ cat "$cal"; echo "colour = 3"; } > cal_unknown_key.toml
{ cat "$cal"; echo "d_m = = 3"; } > cal_syntax.toml
sed 's/^width_px *=.*/width_px = 640/' "$cal" > cal_wrong_width.toml

# Samples tables (CSV) with one defect each, from a clean synthetic table.
"$S" -q synth-samples --tracks 40 --frames 200 --seed 3 -o good.csv >/dev/null
"$S" -q synth-samples --tracks 40 --frames 200 --seed 4 -o other.h5 >/dev/null
cp "$ROOT/data_samples/ptv_samples_synthetic.h5" good.h5
hdr=$(grep -n '^particle' good.csv | cut -d: -f1)
row=$((hdr + 5))
col() { awk -F, -v h="$hdr" -v c="$1" 'NR==h{for(i=1;i<=NF;i++) if($i==c) print i}' good.csv; }
edit() {  # edit OUT COLUMN VALUE: one data row's field replaced
  awk -F, -v OFS=, -v r="$row" -v c="$(col "$2")" -v v="$3" 'NR==r{$c=v} {print}' good.csv > "$1"
}
edit nan_vz.csv vz nan
edit frac_frame.csv frame 3.5
edit neg_frame.csv frame -2
edit neg_particle.csv particle -1
edit word_vz.csv vz fast
edit inf_z.csv z inf
awk -F, -v OFS=, -v r="$row" 'NR==r{NF=NF-2} {print}' good.csv > short_row.csv
c=$(col vz); awk -F, -v OFS=, -v c="$c" '/^#/{print; next} {$c=""; sub(",,", ","); sub(",$", ""); print}' good.csv > no_vz.csv
grep -v '^# calibration:' good.csv > no_calibration.csv
grep -v '^# units:' good.csv > no_units.csv
sed 's/^# units: \(.*\)vz=m\/s/# units: \1vz=mm\/s/' good.csv > mm_units.csv
sed 's/d=\([0-9.e-]*\),/d=-1,/' good.csv > negative_d.csv
head -n "$hdr" good.csv > header_only.csv
: > empty.csv
awk -v r="$row" '{print} NR==r{print}' good.csv > dup_row.csv
echo "not hdf5" > corrupt.h5
n=$(stat -c %s good.h5); head -c $((n / 3)) good.h5 > truncated.h5
printf 'a,b\n1,2\n' > other_table.csv

# TOML files.
printf 'no_such_key = 1\n' > unknown_key.toml
printf '[gamma]\nwindow = 8\n' > gamma_wrong_type.toml
printf 'frames = \n' > syntax.toml
printf '[bootstrap]\nresamples = 10\n' > gamma_few_resamples.toml
printf 'frames = 3.5\n' > synth_frac_frames.toml

# DEM: a run folder with a checkpoint (a few steps of the quick bedload case), broken copies.
"$S" -q dem run --config "$ROOT/data_samples/dem/quick_bedload.toml" --output-dir dem_run \
  --max-steps 5 >/dev/null
"$S" -q dem run --config "$ROOT/data_samples/dem/quick_bedload.toml" --seed 99 \
  --output-dir dem_other --max-steps 5 >/dev/null
cp -r dem_run dem_truncated; n=$(stat -c %s dem_run/checkpoint.bin)
head -c $((n / 2)) dem_run/checkpoint.bin > dem_truncated/checkpoint.bin
cp -r dem_run dem_flipped
printf '\xff\xff\xff\xff\xff\xff\xff\xff' | dd of=dem_flipped/checkpoint.bin bs=1 seek=$((n / 2)) conv=notrunc status=none
cp -r dem_run dem_foreign; cp dem_other/checkpoint.bin dem_foreign/checkpoint.bin
cp -r dem_run dem_no_config; rm dem_no_config/config.toml
mkdir -p dem_empty
printf '[[case]]\nname = "a"\n"flow.no_such" = 1\n' > sweep_unknown.toml
printf 'output_dir = "x"\n' > sweep_no_case.toml
printf '[[case]]\nname = "a"\n"flow.s" = 2\n[[case]]\nname = "a"\n"flow.s" = 3\n' > sweep_duplicate.toml
printf '[[case]]\nname = "a"\n"flow.s" = 0.5\n' > sweep_bad_value.toml
printf '[[case]]\nname = "a"\n"flow.s" = 2\n"domain.length_x" = 24\n' > sweep_one.toml

# Campaigns.
printf 'title = "t"\n[[run]]\nlabel = "fine"\nsamples = "missing.h5"\nu_star = 0.3\nu_star_t = 0.2\n' > campaign_missing.toml
printf 'title = "t"\n[[run]]\nlabel = "fine"\nu_star = 0.3\nu_star_t = 0.2\n' > campaign_no_input.toml
printf 'title = "t"\ncolour = 1\n' > campaign_unknown.toml
printf 'title = "t"\n[[run]]\nlabel = "fine"\nsamples = "good.h5"\nu_star = 0.3\n' > campaign_no_threshold.toml
printf 'title = "t"\n[[run]]\nlabel = "fine"\nsamples = "good.h5"\nu_star = -1\nu_star_t = 0.2\n' > campaign_negative_ustar.toml
printf 'title = "t"\n[[run]]\nlabel = "fine"\nframes = "rec/frames"\nu_star = 0.3\nu_star_t = 0.2\n' > campaign_no_calibration.toml
printf 'title = "t"\n' > campaign_empty.toml
printf 'title = "t"\n[dem]\nsweep = "dem_empty"\n' > campaign_empty_sweep.toml
echo "fixtures ready in $D"
