#!/usr/bin/env bash
# Runs a canned pipeline that must end with a given exit code, and checks that
# metrics.json has each KEY=VALUE (numerically equal; a VALUE that is not a
# number must equal the metric's text).
#   expect_exit.sh CODE MSPIPE PIPELINE OUT_DIR KEY=VALUE... [-- MSPIPE_ARGS...]
set -uo pipefail
expected=$1 mspipe=$2 pipeline=$3 out=$4
shift 4
checks=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do checks+=("$1"); shift; done
[ "${1:-}" = "--" ] && shift
rm -rf "$out"
"$mspipe" run "$pipeline" --out "$out" --quiet "$@"
code=$?
[ "$code" = "$expected" ] || { echo "exit code $code, expected $expected"; exit 1; }
. "$(dirname "$0")/metrics.sh"
for c in "${checks[@]}"; do
  k=${c%%=*} want=${c#*=}
  if [[ $want =~ ^-?[0-9]+(\.[0-9]*)?([eE][-+]?[0-9]+)?$ ]]; then
    value=$(metric_value "$out/metrics.json" "$k") || exit 1
    awk -v v="$value" -v w="$want" 'BEGIN { exit !(v + 0 == w + 0) }' || { echo "$k = $value, expected $want"; exit 1; }
  else
    grep -q "^ *\"$k\": \"$want\",\{0,1\} *\$" "$out/metrics.json" ||
      { echo "$k is not \"$want\":"; grep "\"$k\"" "$out/metrics.json"; exit 1; }
  fi
done
echo "ok: $pipeline ended with $expected"
