#!/usr/bin/env bash
# The configuration table of docs/medical-slam.md: pipelines/medical_slam_synthetic.yaml (300 frames, one seed)
# on every scene with every filter configuration, then RGB-D with and without the breathing model. Runs one at a
# time and --sequential, so that slam.track_ms_median is the tracking time alone (the network and the renderer
# never share the cores with it). Prints a markdown table: ATE, tracked fraction, tracking time per frame, the
# filters' part of it (input included) and that part against the scene's unfiltered tracking time (the median of
# three unfiltered runs: single runs' tracking medians vary by up to 30 % on a shared machine, the filters' own
# time much less).
#   scripts/medical_slam_configs.sh [SEED] [OUT]     e.g. scripts/medical_slam_configs.sh 3 runs/ms_configs_s3
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
mspipe=${MSPIPE:-$root/build/bin/mspipe}
seed=${1:-3}
out=${2:-$root/runs/medical_slam_configs_s$seed}  # run folders do not name the seed: one OUT per seed
mkdir -p "$out"
# name|arguments
scenes=(
  "a_static|--set instruments=0"
  "b_2_instruments|--set instruments=2"
  "b_3_crossing|--set instruments=3 --set instrument_spread=-1"
  "c_breathing|--set instruments=0 --set breathing=true"
  "d_both|--set instruments=3 --set instrument_spread=-1 --set breathing=true"
)
# name|filters|combination
filters=(
  "none|none|union"
  "epipolar|epipolar|union"
  "reprojection|reprojection|union"
  "appearance|appearance|union"
  "semantic|semantic|union"
  "epipolar+semantic union|epipolar,semantic|union"
  "epipolar+semantic intersection|epipolar,semantic|intersection"
  "epipolar+semantic prior|epipolar,semantic|prior"
  "reprojection+semantic intersection|reprojection,semantic|intersection"
  "all four, union|epipolar,reprojection,appearance,semantic|union"
)
# RGB-D with and without the breathing model: name|scene arguments|filters
breathing=(
  "c_breathing|--set instruments=0 --set breathing=true|none"
  "d_both|--set instruments=3 --set instrument_spread=-1 --set breathing=true|semantic"
)
run() {  # DIR ARGS...
  local d=$1
  shift
  # A finished run is kept; an interrupted one (its metrics say so) is run again.
  [ -f "$d/metrics.json" ] && ! grep -q '"run.status": "interrupted"' "$d/metrics.json" && return 0
  rm -rf "$d"
  # shellcheck disable=SC2068
  "$mspipe" run "$root/pipelines/medical_slam_synthetic.yaml" --sequential --quiet --out "$d" --set seed="$seed" \
    --set max_ate_m=1 $@ >"$d.log" 2>&1 || echo "run $d failed: see $d.log" >&2
}
for s in "${scenes[@]}"; do
  IFS='|' read -r sn sargs <<<"$s"
  for f in "${filters[@]}"; do
    IFS='|' read -r fn fl comb <<<"$f"
    # shellcheck disable=SC2086
    run "$out/${sn}__${fn// /_}" $sargs --set filters="$fl" --set combination="$comb"
  done
  for r in 2 3; do
    # shellcheck disable=SC2086
    run "$out/${sn}__none_run$r" $sargs --set filters=none
  done
done
for b in "${breathing[@]}"; do
  IFS='|' read -r sn sargs fl <<<"$b"
  for model in false true; do
    # shellcheck disable=SC2086
    run "$out/rgbd_${sn}__${fl}__model_${model}" $sargs --set mode=rgbd --set filters="$fl" \
      --set breathing_model="$model"
  done
done
python3 - "$out" <<'PY'
import json, os, sys
out = sys.argv[1]
pct = lambda v: "" if v is None else f"{100 * v:.1f} %"  # runs from before the metric existed: blank
def load(d):
    p = os.path.join(out, d, "metrics.json")
    return json.load(open(p)) if os.path.exists(p) else None
runs = sorted(d for d in os.listdir(out) if os.path.isdir(os.path.join(out, d)))
order = ["none", "epipolar", "reprojection", "appearance", "semantic", "epipolar+semantic_union",
         "epipolar+semantic_intersection", "epipolar+semantic_prior", "reprojection+semantic_intersection",
         "all_four,_union"]
scenes = sorted({d.split("__")[0] for d in runs if not d.startswith("rgbd_")})
print("| scene | view covered (mean, max) | filters | ATE (se3) | ATE / path | tracked, of all frames | tracking ms/frame | filters ms/frame | filters / unfiltered tracking | rejected/frame |")
print("|---|---|---|---|---|---|---|---|---|---|")
for scene in scenes:
    base = [load(d) for d in runs if d == scene + "__none" or d.startswith(scene + "__none_run")]
    base_ms = sorted(m["slam.track_ms_median"] for m in base if m)
    t0 = base_ms[len(base_ms) // 2] if base_ms else None
    for fn in order:
        d = scene + "__" + fn
        if d not in runs: continue
        m = load(d)
        if not m or "ate.ate_rmse_m" not in m:
            why = "never initialised" if m and m.get("slam.initializations", 1) == 0 else "failed"
            print(f"| {scene} | | {fn.replace('_', ' ')} | {why} | | 0 % | | | | |"); continue
        rej = sum(v for k, v in m.items() if k.startswith("slam.rejected.")) / max(1, m.get("slam.frames", 1))
        if fn == "none":
            t = f"{t0:.2f} (median of {', '.join(f'{x:.2f}' for x in base_ms)})"
        else:
            t = f"{m['slam.track_ms_median']:.2f}"
        fms = m.get("slam.filter_ms_median")
        share = f"{100 * fms / t0:.0f} %" if fms is not None and t0 else ""
        fms = f"{fms:.2f}" if fms is not None else ""
        print(f"| {scene} | {100*m.get('scene.instrument_fraction_mean',0):.1f} %, {100*m.get('scene.instrument_fraction_max',0):.1f} % | "
              f"{fn.replace('_', ' ')} | {1000*m['ate.ate_rmse_m']:.3f} mm | {m['ate.ate_percent_of_length']:.2f} % | "
              f"{pct(m.get('slam.tracked_fraction_all'))} | {t} | {fms} | {share} | {rej:.1f} |")
print()
print("| scene (RGB-D) | filters | breathing model | ATE (se3) | ATE / path | ATE as tracked (se3) | tracked | tracking ms/frame | rate found /min | residual mm | treated as static mm |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for d in runs:
    if not d.startswith("rgbd_"): continue
    m = load(d)
    _, rest = d.split("_", 1)
    scene, fl, model = rest.split("__")
    if not m or "ate.ate_rmse_m" not in m: print(f"| {scene} | {fl} | {model} | failed | | | | | | | |"); continue
    online = m.get("ate_online.ate_rmse_m")  # the poses as tracked (runs from before the node existed: blank)
    online = "" if online is None else f"{1000 * online:.3f} mm"
    rate = m.get("slam.breathing_rate_per_minute")
    res = m.get("slam.breathing_residual_rms_m")
    stat = m.get("slam.breathing_static_rms_m")
    res = None if res is None else 1000 * res
    stat = None if stat is None else 1000 * stat
    f = lambda v, p: "" if v is None else f"{v:.{p}f}"
    print(f"| {scene} | {fl} | {model.replace('model_', '')} | {1000*m['ate.ate_rmse_m']:.3f} mm | {m['ate.ate_percent_of_length']:.2f} % | "
          f"{online} | {pct(m.get('slam.tracked_fraction_all'))} | {m['slam.track_ms_median']:.2f} | {f(rate, 2)} | {f(res, 2)} | {f(stat, 2)} |")
PY
