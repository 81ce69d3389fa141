#!/usr/bin/env bash
# Runs a EuRoC pipeline on a monocular (cam0-only) recording: a scratch copy of
# ../shared/data/euroc_v101_micro made of symbolic links to its cam0, ground truth
# and body files, without cam1 (the data are never copied into the repository).
# Then hands over to run.sh with --set dataset=<the scratch copy>.
#   euroc_cam0_only.sh MSPIPE PIPELINE OUT_DIR KEY... [-- MSPIPE_ARGS...]
set -euo pipefail
mspipe=$1 pipeline=$2 out=$3
data="$(cd "$(dirname "$pipeline")/.." && pwd)/../shared/data/euroc_v101_micro/mav0"
if [ ! -d "$data" ]; then echo "skipped: $data is missing"; exit 77; fi
scratch="$out.cam0_only"
rm -rf "$scratch"
mkdir -p "$scratch/mav0"
for f in cam0 state_groundtruth_estimate0 body.yaml; do ln -s "$data/$f" "$scratch/mav0/$f"; done
[ ! -e "$scratch/mav0/cam1" ] || { echo "the scratch recording has a cam1"; exit 1; }
shift 3
args=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do args+=("$1"); shift; done
[ "${1:-}" = "--" ] && shift
bash "$(dirname "$0")/run.sh" "$mspipe" "$pipeline" "$out" "${args[@]}" -- --set dataset="$scratch" "$@"
