#!/usr/bin/env bash
# The CI sweep end to end (workflows/sweeps/ci_small.yaml, 2 configurations x 2
# seeds): every cell runs and its values are gated; a second invocation runs
# nothing; changing one configuration's arguments re-runs only its cells; a bad
# sweep file is refused naming the file and the key.
#   sweep_ci.sh MSPIPE SOURCE_DIR WORK_DIR
set -euo pipefail
mspipe=$1 src=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
runs=$work/runs
smk() { snakemake -s "$src/workflows/Snakefile" -d "$work" --cores 2 --config mspipe="$mspipe" runs="$runs" "$@"; }
fail() { echo "FAIL: $*" >&2; exit 1; }

smk sweep="$src/workflows/sweeps/ci_small.yaml" -q >"$work/first.log" 2>&1 || { cat "$work/first.log"; fail "the sweep did not run"; }
out=$runs/ci_small
/usr/bin/python3 - "$out/results.csv" <<'PY' || fail "results.csv"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == 4, f"{len(rows)} rows, expected 4"
bound_mm = {"monocular": 1.0, "rgbd": 0.5}  # measured 0.12-0.17 and 0.03 mm (docs/sweeps.md)
for r in rows:
    assert r["exit_code"] == "0" and r["run_status"] == "ok", r
    ate_mm = 1000 * float(r["ate.ate_rmse_m"])
    assert ate_mm < bound_mm[r["configuration"]], f"{r['configuration']} seed {r['seed']}: ATE {ate_mm:.3f} mm"
    assert float(r["ate.tracked_fraction"]) >= 0.95, r
    print(f"{r['configuration']} seed {r['seed']}: ATE {ate_mm:.3f} mm, tracked {r['ate.tracked_fraction']}")
PY
grep -q "| monocular | 2/2 |" "$out/tables.md" || fail "tables.md has no monocular row"
for m in ate.ate_rmse_m ate.tracked_fraction slam.keyframes; do
  [ -s "$out/plots/$m.png" ] || fail "no plot for $m"
done

mtimes() { for f in "$out"/"$1"/seed*.cell.json; do stat -c %.9Y "$f"; done; }
before_mono=$(mtimes monocular) before_rgbd=$(mtimes rgbd)
smk sweep="$src/workflows/sweeps/ci_small.yaml" >"$work/second.log" 2>&1 || { cat "$work/second.log"; fail "second run"; }
grep -q "Nothing to be done" "$work/second.log" || { cat "$work/second.log"; fail "the second invocation ran jobs"; }
[ "$(mtimes monocular)" = "$before_mono" ] && [ "$(mtimes rgbd)" = "$before_rgbd" ] || fail "cells re-ran"

# One configuration's arguments change: only its cells run again.
sed 's|rgbd: {pipeline: pipelines/synthetic_slam_rgbd.yaml}|rgbd: {pipeline: pipelines/synthetic_slam_rgbd.yaml, set: {frames: 60}}|' \
  "$src/workflows/sweeps/ci_small.yaml" >"$work/changed.yaml"
grep -q "frames: 60" "$work/changed.yaml" || fail "the test's edit of the sweep file did not apply"
smk sweep="$work/changed.yaml" -q >"$work/third.log" 2>&1 || { cat "$work/third.log"; fail "third run"; }
[ "$(mtimes monocular)" = "$before_mono" ] || fail "the monocular cells re-ran for an rgbd change"
[ "$(mtimes rgbd)" != "$before_rgbd" ] || fail "the rgbd cells did not re-run after their arguments changed"
grep -q "| rgbd | .*frames=60" "$out/tables.md" || fail "tables.md does not show the new rgbd arguments"

# A bad sweep file is refused before anything runs, naming the file and the key.
printf 'sweep: 1\nname: bad\npipeline: pipelines/synthetic_slam.yaml\nseeds: 5-2\nmetrics: [ate.ate_rmse_m]\n' >"$work/bad.yaml"
if smk sweep="$work/bad.yaml" >"$work/bad.log" 2>&1; then fail "a bad sweep file ran"; fi
grep -q "$work/bad.yaml: seeds: '5-2' is not a range" "$work/bad.log" || { cat "$work/bad.log"; fail "bad sweep message"; }
[ ! -d "$runs/bad" ] || fail "a bad sweep file left runs"
echo "sweep_ci: ok"
