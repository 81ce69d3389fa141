#!/usr/bin/env bash
# Runs a canned pipeline once per seed and gates the mean of one metric: a
# claim such as "within 1.5x the static ATE" holds over seeds, and one seed's
# run is one draw of the scene. Each run must also have every KEY (KEY>=VALUE:
# at least VALUE), as in run.sh.
#   mean_over_seeds.sh MSPIPE PIPELINE OUT_DIR "SEEDS" METRIC MAX_MEAN [KEY...] [-- MSPIPE_ARGS...]
set -euo pipefail
mspipe=$1 pipeline=$2 out=$3 seeds=$4 metric=$5 max_mean=$6
shift 6
keys=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do keys+=("$1"); shift; done
[ "${1:-}" = "--" ] && shift
run_sh="$(dirname "$0")/run.sh"
. "$(dirname "$0")/metrics.sh"
values=()
for s in $seeds; do
  bash "$run_sh" "$mspipe" "$pipeline" "$out/seed_$s" "$metric" "${keys[@]}" -- "$@" --set seed="$s"
  v=$(metric_value "$out/seed_$s/metrics.json" "$metric")
  echo "seed $s: $metric = $v"
  values+=("$v")
done
mean=$(printf '%s\n' "${values[@]}" | awk '{ s += $1 } END { printf "%.9g", s / NR }')
echo "mean $metric over seeds $seeds: $mean (at most $max_mean)"
awk -v m="$mean" -v b="$max_mean" 'BEGIN { exit !(m + 0 <= b + 0) }' ||
  { echo "mean $metric = $mean is above $max_mean"; exit 1; }
