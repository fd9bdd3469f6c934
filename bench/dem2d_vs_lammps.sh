#!/usr/bin/env bash
# DEM2D-BED-4k (../shared/bench/dem2d-bed-4k): splash's DEM kernel against LAMMPS `pair granular`
# on the same machine, alternating the two programs; prints particle-steps per second of each
# round and the ratio, plus splash on 2 threads. Installs LAMMPS (Debian package) if missing.
#
# Usage: bench/dem2d_vs_lammps.sh [BUILD_DIR] [ROUNDS]    (BUILD_DIR built with
#        -DSPLASH_BUILD_BENCHMARKS=ON; default build-bench)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build-bench}
rounds=${2:-3}
bench_dir=$root/../shared/bench/dem2d-bed-4k
command -v lmp >/dev/null || apt-get install -y lammps >/dev/null
if [ ! -x "$build/bench/dem2d_bed_benchmark" ]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DSPLASH_BUILD_BENCHMARKS=ON >/dev/null
  cmake --build "$build" -j2 --target dem2d_bed_benchmark >/dev/null
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$bench_dir"/* "$work/"
cd "$work"
echo "# setting up LAMMPS' restart (in.setup, ~2-3 min)" >&2
OMP_NUM_THREADS=1 lmp -in in.setup -log log.setup >/dev/null
echo "round,program,threads,particle_steps_per_s"
for r in $(seq 1 "$rounds"); do
  OMP_NUM_THREADS=1 lmp -in in.bench -var variant granular -var nsteps 20000 -log log.bench >/dev/null
  loop=$(grep "Loop time" log.bench | tail -1 | awk '{print $4}')
  lmp_rate=$(awk -v t="$loop" 'BEGIN{printf "%.4g", 4200*20000/t}')
  echo "$r,lammps-granular,1,$lmp_rate"
  s1=$("$build/bench/dem2d_bed_benchmark" bed_initial.csv --threads 1 | sed 's/.*particle_steps_per_s \([^ ]*\).*/\1/')
  echo "$r,splash,1,$s1"
  s2=$(OMP_WAIT_POLICY=active "$build/bench/dem2d_bed_benchmark" bed_initial.csv --threads 2 | sed 's/.*particle_steps_per_s \([^ ]*\).*/\1/')
  echo "$r,splash,2,$s2"
  awk -v a="$s1" -v b="$lmp_rate" -v c="$s2" 'BEGIN{printf "# round ratio splash/lammps (1 core) %.2f; splash 2-thread speed-up %.2f\n", a/b, c/a}' >&2
done
