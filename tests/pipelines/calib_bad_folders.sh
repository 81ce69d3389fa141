#!/usr/bin/env bash
# Issue 24: calib_stereo_chessboard.yaml on a copy of OpenCV's stereo sample
# made wrong in one way, which must end with 65 and a message naming the file.
#   calib_bad_folders.sh CASE MSPIPE SOURCE_DIR SCRATCH
#   CASE: unpaired (13 left, 8 right images) or garbage_reference (left_intrinsics.yml holds text)
set -uo pipefail
case_=$1 mspipe=$2 src=$3 scratch=$4
data=$src/../shared/data/calib/opencv_stereo_chessboard
[ -d "$data" ] || { echo "skip: $data missing"; exit 77; }
rm -rf "$scratch" && mkdir -p "$scratch/images"
for f in "$data"/left*.jpg "$data"/right*.jpg "$data"/left_intrinsics.yml; do ln -s "$f" "$scratch/images/"; done
case $case_ in
  unpaired)
    n=0
    for f in "$scratch"/images/right*.jpg; do n=$((n + 1)); [ $n -gt 8 ] && rm "$f"; done
    pattern="13 left images .* but 8 right images"
    ;;
  garbage_reference)
    rm "$scratch/images/left_intrinsics.yml" && echo "garbage: [unclosed" > "$scratch/images/left_intrinsics.yml"
    pattern="left_intrinsics.yml:2: not valid YAML: column 1: end of sequence flow not found"
    ;;
  *) echo "unknown case $case_"; exit 2 ;;
esac
exec bash "$src/tests/pipelines/expect_error.sh" 65 "$pattern" -- "$mspipe" run \
  "$src/pipelines/calib_stereo_chessboard.yaml" --set images="$scratch/images" --out "$scratch/out" --quiet
