#!/usr/bin/env bash
# Builds the libFuzzer harnesses (fuzz/) with clang into build-fuzz/ and runs
# each for SECONDS_PER_HARNESS (default 30), two at a time. Prints the
# executions per harness; fails when any finds a crash, a sanitizer report, a
# leak, a timeout (-timeout) or an allocation above -rss_limit_mb, and keeps
# the reproducer in build-fuzz/crashes/. Reproduce one with
#   build-fuzz/bin/fuzz_NAME build-fuzz/crashes/NAME-crash-...
# and make it a regression input (fuzz/regressions/NAME/, fuzz/README.md).
#
#   scripts/fuzz.sh [SECONDS_PER_HARNESS] [HARNESS...]
#
# FUZZ_BUILD_DIR (default build-fuzz), JOBS (build, default 2), FUZZ_JOBS
# (harnesses at once, default 2), FUZZ_SEED (default 1: libFuzzer mutates in
# the same order on every machine, so a CI run from a fresh clone repeats the
# start of what a longer local run from an empty build-fuzz/corpus went
# through; 0 for a random order, to explore). fuzz_pipeline validates against the plugins
# of the ordinary build (BUILD_DIR, default build/: scripts/build.sh first).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-30}
shift || true
build=${FUZZ_BUILD_DIR:-$root/build-fuzz}
plugins=${MSPIPE_FUZZ_PLUGIN_DIR:-${BUILD_DIR:-$root/build}/lib/mspipe/plugins}
shared=$root/../shared/data
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$root} CCACHE_NOHASHDIR=${CCACHE_NOHASHDIR:-1}

command -v clang++ > /dev/null || { echo "fuzz: clang++ not found (scripts/setup.sh installs it)" >&2; exit 1; }
[ -d "$plugins" ] || echo "fuzz: no plugins in $plugins: fuzz_pipeline sees no stage types (run scripts/build.sh)" >&2

start=$(date +%s)
mkdir -p "$build"
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMSPIPE_FUZZ=ON \
  -DMSPIPE_BUILD_TESTS=OFF -DMSPIPE_BUILD_BENCH=OFF -DMSPIPE_FUZZ_PLUGIN_DIR="$plugins" > "$build/configure.log" 2>&1 \
  || { cat "$build/configure.log"; exit 1; }
cmake --build "$build" --target mspipe_fuzz --parallel "${JOBS:-2}" > "$build/build.log" 2>&1 \
  || { tail -50 "$build/build.log"; exit 1; }
echo "fuzz: built in $(($(date +%s) - start)) s"

if [ $# -gt 0 ]; then
  harnesses=("$@")
else
  harnesses=()
  for b in "$build"/bin/fuzz_*; do harnesses+=("$(basename "$b" | sed 's/^fuzz_//')"); done
fi

# Extra inputs, copied at run time into build-fuzz/inputs/ (never into git:
# ../shared/data has its own licences): files of a harness's format from
# ../shared/data and the tests, and for the folder readers, inputs assembled
# from a real folder (the files joined by "%%%" lines, as fuzz_support.hpp splits them).
collect() {  # collect HARNESS FILE...
  local dir=$build/inputs/$1
  shift
  mkdir -p "$dir"
  for f in "$@"; do [ -f "$f" ] && [ "$(stat -c %s "$f")" -le 1100000 ] && cp "$f" "$dir/" || true; done
}
rm -rf "$build/inputs" "$build/crashes"
mkdir -p "$build/crashes" "$build/logs"
shopt -s nullglob
collect trajectory "$shared"/trajectories/*.txt "$root"/tests/pipelines/data/*.txt
collect calibration "$shared"/calib/*/*.yml "$shared"/calib/*/*.yaml "$shared"/calib/*/*.xml
collect pipeline "$root"/pipelines/*.yaml "$root"/plugins/*/tests/pipelines/*.yaml
for ext in ply pcd obj stl vtk; do
  collect "model_$ext" "$shared"/clouds/*."$ext" "$shared"/meshes/*."$ext" "$shared"/meshes/*/*."$ext" \
    "$root"/tests/pipelines/data/reliability/*."$ext"
done
collect bow_vocabulary
collect map_file
collect tum_rgbd
euroc=$shared/euroc_v101_micro/mav0
if [ -f "$euroc/cam0/sensor.yaml" ]; then
  mkdir -p "$build/inputs/euroc"
  for cam in cam0 cam1; do
    { cat "$euroc/$cam/sensor.yaml"; printf '\n%%%%%%\n'; head -40 "$euroc/$cam/data.csv"; } > "$build/inputs/euroc/$cam.txt"
  done
fi

run_one() {  # run_one HARNESS: fuzzes, then prints one summary line
  local h=$1 max_len=16384
  case $h in model_* | map_file | bow_vocabulary) max_len=65536 ;; esac
  mkdir -p "$build/corpus/$h"
  # The first folder receives what the fuzzer finds; libFuzzer stops at a missing one.
  local dirs=("$build/corpus/$h") d
  for d in "$root/fuzz/seeds/$h" "$root/fuzz/regressions/$h" "$build/inputs/$h"; do [ -d "$d" ] && dirs+=("$d"); done
  local rc=0
  MSPIPE_FUZZ_PLUGIN_DIR=$plugins "$build/bin/fuzz_$h" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -seed="${FUZZ_SEED:-1}" -reload=0 \
    -max_len=$max_len -print_final_stats=1 -artifact_prefix="$build/crashes/$h-" "${dirs[@]}" \
    > "$build/logs/$h.log" 2>&1 || rc=$?
  local execs rate
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$build/logs/$h.log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$build/logs/$h.log" | tail -1)
  if [ $rc -eq 0 ]; then
    printf '%-16s %10s executions %7s/s  corpus %5s  ok\n' "$h" "${execs:-?}" "${rate:-?}" \
      "$(find "$build/corpus/$h" -type f | wc -l)"
  else
    printf '%-16s %10s executions  FOUND (exit %d): %s; log %s\n' "$h" "${execs:-?}" $rc \
      "$(grep -m1 -E '^==[0-9]+==ERROR|^SUMMARY|deadly signal|uncaught|out-of-memory|timeout' "$build/logs/$h.log" \
        | cut -c1-160)" "$build/logs/$h.log"
    # A finding already written down as open (fuzz/known_open.txt: harness, then why) is reported, not failed:
    # CI keeps gating every other harness while it is being fixed.
    if grep -q "^$h " "$root/fuzz/known_open.txt" 2>/dev/null; then
      echo "$h: known open finding (fuzz/known_open.txt): $(grep -m1 "^$h " "$root/fuzz/known_open.txt" | cut -d' ' -f2-)"
      return 0
    fi
    return 1
  fi
}

echo "fuzz: ${#harnesses[@]} harnesses, $seconds s each, ${FUZZ_JOBS:-2} at a time"
failed=0
running=0
for h in "${harnesses[@]}"; do
  [ -x "$build/bin/fuzz_$h" ] || { echo "fuzz: no harness fuzz_$h" >&2; failed=1; continue; }
  run_one "$h" &
  running=$((running + 1))
  if [ $running -ge "${FUZZ_JOBS:-2}" ]; then
    wait -n || failed=1
    running=$((running - 1))
  fi
done
while [ $running -gt 0 ]; do
  wait -n || failed=1
  running=$((running - 1))
done
echo "fuzz: done in $(($(date +%s) - start)) s"
if [ $failed -ne 0 ]; then
  echo "fuzz: reproducers in $build/crashes/:" >&2
  ls -l "$build/crashes" >&2
  exit 1
fi
