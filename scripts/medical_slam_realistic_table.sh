#!/usr/bin/env bash
# The realistic-scene table of docs/medical-slam.md (issue 23): pipelines/medical_slam_synthetic.yaml with
# realism=realistic, 300 frames, on reporting seeds, for every scene (static; three crossing instruments in view
# from the first frame; breathing; both), SLAM mode and filter configuration. Each run is --sequential (the
# tracker never shares its thread with the renderer or the network); JOBS runs go side by side (default 2, so
# compare times only within one table). Prints markdown tables, one per mode and seed: per scene and configuration
# the fraction of all frames with a pose in the final trajectory (monocular: with the frames before the map,
# backfilled) and of those tracked online, the frames before initialisation, the ATE (se3; sim3 too for
# monocular), the ATE of an estimate that never moves on the same frames, tracking and SLAM wall time per frame,
# and the filters' share of the unfiltered tracking time of the same scene and seed.
#   scripts/medical_slam_realistic_table.sh OUT "SEEDS" "MODES" [CONFIG_SET]
#   e.g. scripts/medical_slam_realistic_table.sh runs/realistic "101 102 103" monocular all
#        scripts/medical_slam_realistic_table.sh runs/realistic 101 "stereo rgbd" short
#   CONFIG_SET: all (none, each filter, pairs, all five), short (none, flow, semantic, epipolar and two pairs),
#   key (none, flow, epipolar + semantic) or model (the breathing-motion model, alone and with filters: the
#   breathing scenes only).
#   scripts/medical_slam_realistic_table.sh OUT --table     # only print the tables of what OUT holds
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
mspipe=${MSPIPE:-$root/build/bin/mspipe}
out=${1:?OUT}
mkdir -p "$out"
# name|arguments
scenes=(
  "static|--set instruments=0"
  "instruments|--set instruments=3 --set instrument_spread=-1"
  "breathing|--set instruments=0 --set breathing=true"
  "both|--set instruments=3 --set instrument_spread=-1 --set breathing=true"
)
all_configs="none epipolar reprojection appearance semantic flow epipolar,semantic flow,semantic flow,epipolar reprojection,semantic epipolar,reprojection,appearance,semantic,flow"
short_configs="none epipolar semantic flow epipolar,semantic flow,semantic"
key_configs="none flow epipolar,semantic"
model_configs="model epipolar,model flow,model semantic,model flow,semantic,model"
mode_args() {
  case $1 in
    monocular) echo "--set mode=monocular" ;;
    stereo) echo "--set mode=stereo --set stereo=true --set lens_distortion=false" ;;
    rgbd) echo "--set mode=rgbd" ;;
    *) echo "unknown mode '$1' (monocular, stereo, rgbd)" >&2; exit 2 ;;
  esac
}
if [ "${2:-}" != "--table" ]; then
  seeds=${2:?SEEDS}
  modes=${3:-monocular}
  case ${4:-all} in
    all) configs=$all_configs ;;
    short) configs=$short_configs ;;
    key) configs=$key_configs ;;
    model) configs=$model_configs ;;
    *) echo "CONFIG_SET: all, short, key or model" >&2; exit 2 ;;
  esac
  jobs=()
  for mode in $modes; do
    margs=$(mode_args "$mode")
    for seed in $seeds; do
      for s in "${scenes[@]}"; do
        IFS='|' read -r sn sargs <<<"$s"
        for c in $configs; do
          # "model" in a configuration is the breathing-motion model, not a filter.
          f=$(echo "$c" | tr ',' '\n' | { grep -vx model || true; } | paste -sd, -)
          extra=""
          if [ "$f" != "$c" ]; then
            case $sn in breathing|both) ;; *) continue ;; esac
            extra="--set breathing_model=true"
          fi
          jobs+=("$out/${mode}__${sn}__${c//,/+}__s$seed|$margs $sargs --set seed=$seed --set filters=${f:-none} $extra")
        done
      done
    done
  done
  run_one() {
    local d=${1%%|*} args=${1#*|}
    # A finished run is kept; an interrupted one is run again.
    [ -f "$d/metrics.json" ] && ! grep -q '"run.status": "interrupted"' "$d/metrics.json" && return 0
    rm -rf "$d"
    # shellcheck disable=SC2086
    "$MSPIPE_BIN" run "$PIPELINE" --sequential --quiet --out "$d" --set realism=realistic --set max_ate_m=1 $args \
      >"$d.log" 2>&1 || echo "run $d failed: see $d.log" >&2
  }
  export -f run_one
  export MSPIPE_BIN=$mspipe PIPELINE=$root/pipelines/medical_slam_synthetic.yaml
  printf '%s\n' "${jobs[@]}" | xargs -d '\n' -P "${JOBS:-2}" -I{} bash -c 'run_one "$1"' _ {}
fi
python3 - "$out" <<'PY'
import json, os, sys, statistics as st
out = sys.argv[1]
runs = {}
for d in sorted(os.listdir(out)):
    p = os.path.join(out, d, "metrics.json")
    if not os.path.isdir(os.path.join(out, d)) or d.count("__") != 3: continue
    mode, scene, config, seed = d.split("__")
    runs.setdefault((mode, scene, config), {})[seed] = json.load(open(p)) if os.path.exists(p) else None
order = ["none", "epipolar", "reprojection", "appearance", "semantic", "flow", "epipolar+semantic", "flow+semantic",
         "flow+epipolar", "reprojection+semantic", "epipolar+reprojection+appearance+semantic+flow",
         "model", "epipolar+model", "flow+model", "semantic+model", "flow+semantic+model"]
scenes = ["static", "instruments", "breathing", "both"]
mean = lambda xs: st.mean(xs) if xs else float("nan")
def get(ms, key, scale=1.0):
    return [scale * m[key] for m in ms if m and key in m]
# One table per mode and seed: a ratio or a share compares runs of one seed only.
for mode, seed in [(m, s) for m in ["monocular", "stereo", "rgbd"] for s in sorted({s for k in runs if k[0] == m for s in runs[k]})]:
    keys = [k for k in runs if k[0] == mode and seed in runs[k]]
    if not keys: continue
    seeds = [seed]
    print(f"\n#### {mode}, seed {seed[1:]}\n")
    sim3 = mode == "monocular"
    print("| scene | view covered by instruments (mean, max) | filters | posed in the final trajectory | tracked online | frames before init | ATE se3 mm |"
          + (" ATE sim3 mm |" if sim3 else "") + " never-moving estimate mm | ATE / static none | tracking ms/frame | SLAM wall ms/frame | filters ms/frame | filters / unfiltered tracking | degraded frames |")
    print("|---" * (14 + sim3) + "|")
    one = lambda key: [v for s, v in runs.get(key, {}).items() if s == seed]
    static_none = mean(get(one((mode, "static", "none")), "ate.ate_rmse_m", 1000))
    for scene in scenes:
        base = one((mode, scene, "none"))
        t0 = mean(get(base, "slam.track_ms_median"))
        for config in order:
            ms = one((mode, scene, config))
            if not ms: continue
            ok = [m for m in ms if m and "ate.ate_rmse_m" in m]
            tracked = get(ms, "slam.tracked_fraction_all", 100)
            posed = get(ms, "slam.posed_fraction", 100) or tracked  # runs before the backfill: as tracked
            init = get(ms, "slam.frames_before_initialization")
            ate = get(ok, "ate.ate_rmse_m", 1000)
            ate3 = get(ok, "ate_sim3.ate_rmse_m", 1000)
            zero = get(ok, "ate.ate_zero_motion_m", 1000)
            fms = get(ms, "slam.filter_ms_median")
            share = f"{100 * mean(fms) / t0:.0f} %" if fms and t0 == t0 and t0 > 0 else ""
            cov = f"{100 * mean(get(ms, 'scene.instrument_fraction_mean')):.0f} %, {100 * max(get(ms, 'scene.instrument_fraction_max') or [0]):.0f} %"
            failed = len(ms) - len(ok)
            print(f"| {scene} | {cov} | {config.replace('+', ' + ')} | {mean(posed):.1f} % | {mean(tracked):.1f} % | "
                  f"{mean(init):.0f} | {mean(ate):.3f}{f' ({failed} failed)' if failed else ''} |"
                  + (f" {mean(ate3):.3f} |" if sim3 else "") +
                  f" {mean(zero):.2f} | {mean(ate) / static_none:.2f}x | {mean(get(ms, 'slam.track_ms_median')):.1f} | "
                  f"{mean(get(ms, 'slam.time_ms_median')):.1f} | {f'{mean(fms):.2f}' if fms else ''} | {share} | "
                  f"{sum(get(ms, 'slam.filter_degraded_frames')):.0f} |")
PY
