#!/usr/bin/env bash
# The bad-input matrix (cases.txt) against one splash binary: every case's exit code and message
# fragment, and never a crash (signal), "unexpected error" or std::bad_alloc. Cases run in
# parallel (SPLASH_JOBS, default: the number of cores). A failing case prints its command and
# output. Usage: run.sh PATH/TO/splash [CASES_FILE]
set -u
S="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
HERE="$(cd "$(dirname "$0")" && pwd)"
CASES="${2:-$HERE/cases.txt}"
ROOT="$(cd "$HERE/../.." && pwd)"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
D="$work/fixtures"
if ! "$HERE/fixtures.sh" "$D" "$S" >"$work/fixtures.log" 2>&1; then
  echo "FAIL: fixtures"; cat "$work/fixtures.log"; exit 1
fi
chmod -R a-w "$D"  # the cases must not change the fixtures

run_case() {  # run_case N EXPECT FRAGMENT COMMAND
  local n=$1 want=$2 frag=$3 cmd=$4 T="$work/case$1"
  mkdir -p "$T"
  ( export S D T ROOT; cd "$T" && timeout 60 bash -c "$cmd" ) >"$T.out" 2>&1
  local rc=$?
  local why=""
  [ "$rc" -eq "$want" ] || why="exit $rc, expected $want"
  if [ -z "$why" ] && [ -n "$frag" ] && ! grep -qF -- "$frag" "$T.out"; then
    why="'$frag' not in the output"
  fi
  if grep -qE "unexpected error|bad_alloc|Segmentation fault|AddressSanitizer|runtime error:" "$T.out"; then
    why="${why:+$why; }crash or unexpected error"
  fi
  [ "$rc" -ge 124 ] && why="${why:+$why; }killed or timed out (exit $rc)"
  if [ -n "$why" ]; then
    { echo "FAIL [$n]: $why"; echo "  command: $cmd"; sed 's/^/  | /' "$T.out" | head -20; } > "$T.result"
  else
    echo "ok" > "$T.result"
    # SPLASH_BAD_INPUT_SHOW=1: also each passing case's last line (to review the messages).
    [ -n "${SPLASH_BAD_INPUT_SHOW:-}" ] && { echo "  [$n] $cmd"; grep -v '%' "$T.out" | tail -1 | sed 's/^/      /'; } >> "$T.result"
  fi
  rm -rf "$T"
}

jobs_max="${SPLASH_JOBS:-$(nproc)}"
n=0
while IFS= read -r line; do
  case "$line" in ''|'#'*) continue ;; esac
  n=$((n + 1))
  want="${line%% ;; *}"; rest="${line#* ;; }"
  frag="${rest%% ;; *}"; cmd="${rest#* ;; }"
  frag="${frag# }"; frag="${frag% }"
  run_case "$n" "$want" "$frag" "$cmd" &
  while [ "$(jobs -rp | wc -l)" -ge "$jobs_max" ]; do wait -n; done
done < "$CASES"
wait
failed=0
for i in $(seq 1 "$n"); do
  if [ "$(head -c 2 "$work/case$i.result" 2>/dev/null)" != "ok" ]; then
    failed=$((failed + 1)); cat "$work/case$i.result" 2>/dev/null || echo "FAIL [$i]: no result"
  elif [ -n "${SPLASH_BAD_INPUT_SHOW:-}" ]; then
    tail -n +2 "$work/case$i.result"
  fi
done
echo "bad-input matrix: $((n - failed)) of $n cases as expected"
[ "$failed" -eq 0 ]
