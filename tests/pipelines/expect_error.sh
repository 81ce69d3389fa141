#!/usr/bin/env bash
# Runs a command that must fail with a given exit code and print a message
# matching a pattern (grep -E) on its output, and no more than 64 KB of it
# (a reader that loops on warnings writes gigabytes), and no line matching a
# --not PATTERN. Exit 77 (skip) when a --needs PATH is missing.
#   expect_error.sh CODE PATTERN [--needs PATH]... [--not PATTERN]... -- COMMAND ARGS...
set -uo pipefail
expected=$1 pattern=$2
shift 2
absent=()
while [ "$1" = "--needs" ] || [ "$1" = "--not" ]; do
  if [ "$1" = "--needs" ]; then
    [ -e "$2" ] || { echo "skip: $2 missing"; exit 77; }
  else
    absent+=("$2")
  fi
  shift 2
done
[ "$1" = "--" ] && shift
log=$(mktemp)
trap 'rm -f "$log"' EXIT
"$@" > "$log" 2>&1
code=$?
size=$(wc -c < "$log")
cat "$log" | head -c 4000
[ "$code" = "$expected" ] || { echo "exit code $code, expected $expected"; exit 1; }
grep -Eq -- "$pattern" "$log" || { echo "no line matches: $pattern"; exit 1; }
[ "$size" -le 65536 ] || { echo "$size bytes of output"; exit 1; }
for a in "${absent[@]}"; do
  ! grep -Eq -- "$a" "$log" || { echo "a line matches what must not be there: $a"; exit 1; }
done
echo "ok: exit $code, message matches"
