#!/usr/bin/env bash
# Same-run timing of `splash gamma` (B = 9999, default intervals + BCa) against scipy's BCa
# bootstrap on the same 20 000-sample table, alternating the two, 3 rounds.
# Usage: bench/gamma_vs_scipy.sh [BUILD_DIR]   (needs python3-scipy: apt-get install python3-scipy)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${1:-build}
SPLASH="$BUILD_DIR/bin/splash"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$SPLASH" -q synth-samples --tracks 2857 --frames 10000 --seed 1 -o "$tmp/s.csv" >/dev/null
for round in 1 2 3; do
  t0=$(date +%s.%N)
  "$SPLASH" -q gamma "$tmp/s.csv" --bca -o "$tmp/out" >/dev/null
  t1=$(date +%s.%N)
  echo "round $round: splash_gamma_seconds=$(echo "$t1 - $t0" | bc)"
  echo "round $round: $(/usr/bin/python3 bench/gamma_vs_scipy.py "$tmp/s.csv")"
done
grep -o '"time_block_bca": {[^}]*}' -A0 "$tmp/out/gamma.json" || python3 -c "
import json; r=json.load(open('$tmp/out/gamma.json'))['runs'][0]; print('splash gamma', r['gamma'], 'tb-t', r['intervals']['time_block_bootstrap_t'], 'bca', r['intervals']['time_block_bca'])"
