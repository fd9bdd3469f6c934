#!/usr/bin/env bash
# What can happen to a run besides bad input: killed at several moments (dem run resumes to the
# same result), the disk full while writing (exit 1 naming the file, no crash, no temporaries
# left; needs root to mount a small tmpfs, else that part is skipped with a message), and a rerun
# into the same output folder for every writer (refused, --overwrite, resumed or replaced as each
# writer documents). Usage: lifecycle.sh PATH/TO/splash
set -u
S="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
w=$(mktemp -d)
mnt="$w/tmpfs"
trap 'mountpoint -q "$mnt" 2>/dev/null && umount "$mnt"; rm -rf "$w"' EXIT
fail=0
ok() { echo "ok: $*"; }
bad() { echo "FAIL: $*"; fail=1; }
expect() {  # expect RC FRAGMENT DESCRIPTION COMMAND...
  local want=$1 frag=$2 what=$3; shift 3
  "$@" >"$w/out" 2>&1
  local rc=$?
  if [ "$rc" -ne "$want" ]; then bad "$what: exit $rc, expected $want"; sed 's/^/  | /' "$w/out" | tail -8
  elif [ -n "$frag" ] && ! grep -qF -- "$frag" "$w/out"; then bad "$what: '$frag' not in output"; sed 's/^/  | /' "$w/out" | tail -8
  else ok "$what"; fi
}
strip() { grep -v -E '"(created_utc|command_line|host|seconds)"' "$1"; }

# ---- dem run killed at several moments, resumed until finished: the uninterrupted result ----
q=(--config "$ROOT/data_samples/dem/quick_bedload.toml" --spinup 20 --averaging 30 --checkpoint-interval 5)
"$S" -q dem run "${q[@]}" --output-dir "$w/ref" >/dev/null 2>&1 || bad "dem: reference run"
for delay in 0.05 0.4 0.9 1.6; do
  d="$w/kill_$delay"
  "$S" -q dem run "${q[@]}" --output-dir "$d" >/dev/null 2>&1 &
  pid=$!; sleep "$delay"; kill -9 "$pid" 2>/dev/null; wait "$pid" 2>/dev/null
  for round in 1 2 3 4 5 6 7 8; do
    [ -e "$d/summary.json" ] && break
    if [ -e "$d/checkpoint.bin" ]; then
      "$S" -q dem run --resume "$d" >/dev/null 2>&1 &
    else  # killed before the first checkpoint: nothing to resume, the folder takes a new run
      "$S" -q dem run "${q[@]}" --output-dir "$d" >/dev/null 2>&1 &
    fi
    pid=$!; sleep 0.7; kill -9 "$pid" 2>/dev/null; wait "$pid" 2>/dev/null
  done
  # Finish it: from its checkpoint, or (a slow machine, e.g. under the sanitizers with other
  # work running, killed every round before the first checkpoint) as a new run in the folder.
  if [ ! -e "$d/summary.json" ]; then
    if [ -e "$d/checkpoint.bin" ]; then
      "$S" -q dem run --resume "$d" >/dev/null 2>&1
    else
      "$S" -q dem run "${q[@]}" --output-dir "$d" >/dev/null 2>&1
    fi
  fi
  ls "$d" | grep -q '^\.tmp-' && bad "dem killed at ${delay} s: temporaries left"
  if diff <(strip "$w/ref/summary.json") <(strip "$d/summary.json") >/dev/null 2>&1; then
    ok "dem run killed at ${delay} s and after every 0.7 s of each resume: the uninterrupted summary"
  else
    bad "dem run killed at ${delay} s: summary differs from the uninterrupted run"
  fi
done

# ---- a full disk --------------------------------------------------------------------------------
"$S" -q synth --frames 12 --width 128 --height 96 --bed-row 90 --grains 400 -o "$w/rec" >/dev/null
mkdir -p "$mnt"
if mount -t tmpfs -o size=64k tmpfs "$mnt" 2>/dev/null; then
  umount "$mnt"
  for kb in 16 200 420 470 520; do
    mount -t tmpfs -o size=${kb}k tmpfs "$mnt"
    "$S" -q synth --frames 12 --width 128 --height 96 --bed-row 90 --grains 400 -o "$mnt/s" >"$w/out" 2>&1
    rc=$?
    if [ "$rc" -eq 0 ]; then ok "synth on a ${kb} kB disk: fits"
    elif [ "$rc" -eq 1 ] && grep -qE "failed|No space|cannot" "$w/out"; then ok "synth on a full ${kb} kB disk: exit 1, $(grep -oE '[^/ ]+: [a-z ]*(failed|No space|cannot)[^;(]*' "$w/out" | head -1)"
    else bad "synth on a full ${kb} kB disk: exit $rc"; tail -3 "$w/out"; fi
    [ -z "$(find "$mnt" -name '.tmp-*')" ] || bad "synth on a full disk left temporaries"
    umount "$mnt"
  done
  for kb in 8 60 120; do
    mount -t tmpfs -o size=${kb}k tmpfs "$mnt"
    expect 1 "track.h5" "track on a full ${kb} kB disk" "$S" -q track "$w/rec/frames" --calib "$w/rec/calibration.toml" -o "$mnt/t"
    [ -z "$(find "$mnt" -name '.tmp-*')" ] || bad "track on a full disk left temporaries"
    [ ! -e "$mnt/t/summary.json" ] || bad "track on a full disk wrote the completion file"
    umount "$mnt"
  done
  for kb in 8 20 40; do
    mount -t tmpfs -o size=${kb}k tmpfs "$mnt"
    expect 1 "failed" "gamma on a full ${kb} kB disk" "$S" -q gamma "$ROOT/data_samples/ptv_samples_synthetic.h5" --resamples 1999 -o "$mnt/g"
    [ ! -e "$mnt/g/gamma.json" ] || bad "gamma on a full disk wrote the completion file gamma.json"
    umount "$mnt"
  done
  for kb in 8 100; do
    mount -t tmpfs -o size=${kb}k tmpfs "$mnt"
    expect 1 "" "dem run on a full ${kb} kB disk" "$S" -q dem run "${q[@]}" --output-dir "$mnt/d"
    [ ! -e "$mnt/d/summary.json" ] || bad "dem on a full disk wrote summary.json"
    umount "$mnt"
  done
else
  echo "skipped: the full-disk cases need a small tmpfs, and this user cannot mount one"
fi

# ---- rerun into the same output folder, for every writer ---------------------------------------
r="$w/rerun"; mkdir -p "$r"
"$S" -q synth --frames 12 --width 128 --height 96 --bed-row 90 --grains 400 --video -o "$r/s" >/dev/null
expect 2 "holds an earlier run" "synth: rerun refused" "$S" -q synth --frames 4 -o "$r/s"
expect 0 "wrote 4 frames" "synth: rerun with --overwrite" "$S" -q synth --frames 4 --width 128 --height 96 --bed-row 90 --grains 400 -o "$r/s" --overwrite
[ "$(ls "$r/s/frames" | wc -l)" -eq 4 ] && [ ! -e "$r/s/frames.avi" ] && ok "synth --overwrite: no frame or video of the earlier run left" || bad "synth --overwrite left the earlier run's files"
"$S" -q track "$r/s/frames" --calib "$r/s/calibration.toml" --csv -o "$r/t" >/dev/null
expect 2 "holds an earlier run" "track: rerun refused" "$S" -q track "$r/s/frames" --calib "$r/s/calibration.toml" -o "$r/t"
expect 0 "wrote" "track: rerun with --overwrite" "$S" -q track "$r/s/frames" --calib "$r/s/calibration.toml" -o "$r/t" --overwrite
[ ! -e "$r/t/tracks.csv" ] && ok "track --overwrite: the earlier run's CSVs removed" || bad "track --overwrite left tracks.csv"
"$S" -q gamma "$ROOT/data_samples/ptv_samples_synthetic.h5" --resamples 1999 -o "$r/g" >/dev/null
expect 2 "holds an earlier run" "gamma: rerun refused" "$S" -q gamma "$ROOT/data_samples/ptv_samples_synthetic.h5" --resamples 1999 -o "$r/g"
"$S" -q synth-samples --seed 5 -o "$r/other.h5" >/dev/null
expect 0 "pooled" "gamma: rerun with --overwrite (two files)" "$S" -q gamma "$ROOT/data_samples/ptv_samples_synthetic.h5" "$r/other.h5" --resamples 1999 -o "$r/g" --overwrite
[ ! -e "$r/g/profiles_pooled.csv" ] && bad "gamma rerun: no pooled profile" || ok "gamma rerun: the new run's profiles written"
expect 2 "already holds a run" "dem run: rerun refused" "$S" -q dem run "${q[@]}" --output-dir "$w/ref"
expect 0 "wrote" "dem run: --resume of a finished run rewrites its outputs" "$S" -q dem run --resume "$w/ref"
"$S" -q synth-samples --seed 3 -o "$r/x.h5" >/dev/null
expect 0 "wrote" "synth-samples: rerun replaces the file" "$S" -q synth-samples --seed 4 -o "$r/x.h5"
expect 0 "" "gamma-coverage: rerun replaces the report" bash -c "'$S' -q gamma-coverage --replications 10 --resamples 1999 --min-tracks 10000 -o '$r/c.md' && '$S' -q gamma-coverage --replications 10 --resamples 1999 --min-tracks 10000 -o '$r/c.md'"
cat > "$r/campaign.toml" <<EOT
title = "rerun"
[[run]]
label = "fine"
samples = "$ROOT/data_samples/ptv_samples_synthetic.h5"
u_star = 0.3
u_star_t = 0.2
EOT
expect 0 "" "compare: run" "$S" -q compare "$r/campaign.toml" --resamples 1999 --output-dir "$r/cmp"
expect 0 "" "compare: rerun replaces its outputs" "$S" -q compare "$r/campaign.toml" --resamples 1999 --output-dir "$r/cmp"
[ -z "$(find "$r" -name '.tmp-*')" ] && ok "no temporaries left by the reruns" || bad "reruns left temporaries"
[ "$fail" -eq 0 ] && echo "lifecycle: all passed"
exit "$fail"
