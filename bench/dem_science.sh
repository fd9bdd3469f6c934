#!/usr/bin/env bash
# Science checks of `splash dem run` (issue 6): runs the given cases and prints one Markdown table
# row per case from its summary.json (Q, M against model.md 7.3, bed, layer height, steadiness,
# closure, wall time). Cases are "NAME|CONFIG|EXTRA FLAGS".
#
# Usage: bench/dem_science.sh OUT_DIR 'bed2|data_samples/dem/bedload_theta2.toml|' \
#            'salt2|data_samples/dem/saltation_theta2.toml|--length-x 500 --averaging 40000'
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
splash=${SPLASH:-$root/build/bin/splash}
out=$1; shift
mkdir -p "$out"
echo "| case | flags | grains | Q (rho_p d U) | Q ref 7.3 | M (rho_p d) | M ref | layer height (d) | phi_b | steady | closure max err | T1 max err | wall s |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for spec in "$@"; do
  IFS='|' read -r name config flags <<<"$spec"
  start=$(date +%s)
  # shellcheck disable=SC2086
  "$splash" -q dem run --config "$root/$config" $flags --output-dir "$out/$name" >"$out/$name.log" 2>&1 || {
    echo "| $name | $flags | FAILED: $(tail -1 "$out/$name.log") |"; continue; }
  wall=$(( $(date +%s) - start ))
  python3 - "$out/$name/summary.json" "$name" "$flags" "$wall" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); name, flags, wall = sys.argv[2:5]
q, m, st = s["Q"], s["M"], s["steady_state"]
print(f"| {name} | {flags} | {s['particles']} | {q['value']:.4g} +- {q['se']:.2g} | {q['reference_model_md_7_3']:.3g} "
      f"| {m['value']:.4g} +- {m['se']:.2g} | {m['reference_model_md_7_3']:.3g} | {s['transport_layer_height']:.3g} "
      f"| {s['bed_solid_fraction']:.3f} | {st['steady']} (Q trend {st['Q_trend_relative_change']:+.2%}, M trend {st['M_trend_relative_change']:+.2%}) "
      f"| {st['stress_closure_max_relative_error']:.2%} | {st['method_of_planes_T1_max_error']:.2%} | {wall} |")
PY
done
