#!/usr/bin/env bash
# The end-to-end bladder pushing over seeds (docs/tasks.md, section 5): runs
# pipelines/bladder_pushing_synthetic.yaml once per seed and setting, one run
# at a time, and prints success rate, apex error, time to the apex and what
# the registration checks did.
#
#   scripts/bladder_pushing_table.sh [SEEDS] [SETTINGS...]
#     SEEDS     e.g. 1-20 (default) or 3-3
#     SETTINGS  static, instruments, breathing (default: all three)
#   MSPIPE=path/to/mspipe (default $BUILD_DIR/bin/mspipe, BUILD_DIR=build)  OUT=folder  FRAMES=150
#   FILTER=epipolar
#
# instruments = 2 instruments, slam.orb without the generator's mask
# (frame_mask=false), the FILTER geometric filter. A run folder that already
# has metrics.json is not run again (delete OUT to start over).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
mspipe=${MSPIPE:-${BUILD_DIR:-$root/build}/bin/mspipe}
out=${OUT:-$root/runs/bladder_pushing_table}
frames=${FRAMES:-150}
filter=${FILTER:-epipolar}
seeds=${1:-1-20}
shift || true
settings=("$@")
[ ${#settings[@]} -eq 0 ] && settings=(static instruments breathing)
first=${seeds%-*}
last=${seeds#*-}

for setting in "${settings[@]}"; do
  case $setting in
    static) args=() ;;
    instruments) args=(--set instruments=2 --set frame_mask=false --set "filters=[$filter]") ;;
    breathing) args=(--set breathing=true) ;;
    *) echo "unknown setting '$setting' (static, instruments, breathing)" >&2; exit 2 ;;
  esac
  for s in $(seq "$first" "$last"); do
    dir=$out/$setting/$s
    mkdir -p "$out/$setting"
    [ -f "$dir/metrics.json" ] && continue
    # Exit 3 (a quality gate: not success, or the tool off the true goal) is a result, and so is a stage
    # failure with metrics.json written (e.g. SLAM never initialised: no map to register); anything else stops.
    rc=0
    "$mspipe" run "$root/pipelines/bladder_pushing_synthetic.yaml" --out "$dir" --quiet --set seed="$s" \
      --set frames="$frames" "${args[@]}" >"$dir.log" 2>&1 || rc=$?
    if [ "$rc" -ne 0 ] && [ "$rc" -ne 3 ] && [ ! -f "$dir/metrics.json" ]; then
      echo "seed $s ($setting): mspipe exited $rc without metrics, see $dir.log" >&2
      exit 1
    fi
  done
done

python3 - "$out" "$first" "$last" "$frames" "$filter" "${settings[@]}" <<'EOF'
import json, statistics, sys
out, first, last, frames, filt = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
settings = sys.argv[6:]
map_s = (frames - 1) / 30.0  # the arm's clock starts with the registration, at the last frame
names = {"static": "static", "instruments": f"2 instruments, no frame mask, [{filt}]",
         "breathing": "breathing (4 mm, 0.25 Hz)"}
def med(v): return f"{statistics.median(v):.2f}" if v else "-"
def worst(v): return f"{max(v):.2f}" if v else "-"
print(f"| scene | success | apex error median (all runs) | worst (all runs) | time to apex median | registered | "
      f"pushed > 10 mm off | checks failed |")
print("|---|---|---|---|---|---|---|---|")
for setting in settings:
    ok, apex_ok, apex_all, times, registered, unsafe, failed = 0, [], [], [], 0, [], {}
    n = 0
    for s in range(first, last + 1):
        m = json.load(open(f"{out}/{setting}/{s}/metrics.json"))
        n += 1
        if "task.outcome" not in m:  # the run stopped before the task (no map, no registration)
            failed.setdefault("run " + m.get("run.status", "?") + f" (slam map points {m.get('slam.map_points', 0):.0f})", []).append(s)
            continue
        apex = m["targets.bladder_apex_error_mm"]
        apex_all.append(apex)
        passed = m.get("registered.passed", 1) == 1
        registered += passed
        if not passed:
            name = m.get("registered.failed_check", "?")
            failed.setdefault(name, []).append(s)
        pushed = "task.time_to_target_s" in m
        err = m.get("task.final_target_error_mm", float("nan"))
        if m["task.outcome"] == "success" and err <= 10:
            ok += 1
            apex_ok.append(apex)
        if pushed:
            times.append(m["task.time_to_target_s"] + map_s)
            if not err <= 10: unsafe.append(f"{s} ({err:.1f} mm)")
    checks = ", ".join(f"{k}: seeds {' '.join(map(str, v))}" for k, v in sorted(failed.items())) or "-"
    print(f"| {names[setting]} | {ok}/{n} | {med(apex_ok)} ({med(apex_all)}) mm | {worst(apex_ok)} ({worst(apex_all)}) mm "
          f"| {med(times)} s | {registered}/{n} | {len(unsafe)}{': ' + ', '.join(unsafe) if unsafe else ''} | {checks} |")
print(f"\nseeds {first}-{last}, {frames} frames; apex error and time over the successful runs (all runs in brackets "
      f"for the error); time to apex over the runs that reached it, from the first frame; 'checks failed' = the "
      f"first failed registration check per run, or why the run stopped before the task.")
EOF
