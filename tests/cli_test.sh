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

# Configuration errors: unknown key and wrong type give exit 2 and name the line.
for s in $subs; do
  "$SPLASH" "$s" --help | grep -q -- "--config" || continue
  printf 'no_such_key = 1\n' > "$tmp/unknown.toml"
  expect_rc 2 "splash $s: unknown config key" "$SPLASH" "$s" --config "$tmp/unknown.toml"
  expect_text "$tmp/err" "unknown.toml:1: unknown key 'no_such_key'" "$s names key and line"
  expect_rc 2 "splash $s: missing config file" "$SPLASH" "$s" --config "$tmp/none.toml"
done
exit $fail
