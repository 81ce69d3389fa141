#!/usr/bin/env bash
# Runs a canned pipeline end to end with the built mspipe and checks that
# metrics.json has the given keys (KEY>=VALUE: and that it is at least VALUE;
# KEY<=VALUE: at most VALUE);
# with --needs-data it skips (exit 77) when ../shared/data is absent.
#   run.sh [--needs-data] MSPIPE PIPELINE OUT_DIR KEY... [-- MSPIPE_ARGS...]
set -euo pipefail
needs_data=0
[ "$1" = "--needs-data" ] && { needs_data=1; shift; }
mspipe=$1 pipeline=$2 out=$3
shift 3
keys=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do keys+=("$1"); shift; done
[ "${1:-}" = "--" ] && shift
data="$(cd "$(dirname "$pipeline")/.." && pwd)/../shared/data"
if [ $needs_data = 1 ] && [ ! -d "$data" ]; then echo "skipped: $data is missing"; exit 77; fi
rm -rf "$out"
"$mspipe" run "$pipeline" --out "$out" --quiet "$@"
. "$(dirname "$0")/metrics.sh"
for k in "${keys[@]}"; do
  bound= op=
  case $k in
    *'>='*) op='>='; bound=${k#*>=}; k=${k%%>=*} ;;
    *'<='*) op='<='; bound=${k#*<=}; k=${k%%<=*} ;;
  esac
  if [ -n "$op" ] && ! [[ $bound =~ ^-?[0-9]+(\.[0-9]*)?([eE][-+]?[0-9]+)?$ ]]; then
    echo "$k$op has no numeric bound ('$bound')"; exit 1
  fi
  grep -q "\"$k\"" "$out/metrics.json" || { echo "metrics.json lacks $k"; cat "$out/metrics.json"; exit 1; }
  if [ -n "$op" ]; then
    value=$(metric_value "$out/metrics.json" "$k")
    if [ "$op" = '>=' ]; then
      awk -v v="$value" -v b="$bound" 'BEGIN { exit !(v + 0 >= b + 0) }' || { echo "$k = $value is below $bound"; exit 1; }
    else
      awk -v v="$value" -v b="$bound" 'BEGIN { exit !(v + 0 <= b + 0) }' || { echo "$k = $value is above $bound"; exit 1; }
    fi
    echo "$k = $value ($op $bound)"
  fi
done
echo "ok: $pipeline"
