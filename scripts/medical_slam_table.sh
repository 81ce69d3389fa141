#!/usr/bin/env bash
# The multi-seed table of docs/medical-slam.md: pipelines/medical_slam_synthetic.yaml (300 frames, monocular
# with kinematic scale, network labels) over seeds, instrument counts and filter configurations; one run at a
# time. Prints a markdown table of the mean and worst ATE per cell, the instruments' share of the view and the
# fraction of all frames tracked (a late initialisation counts as untracked).
#   scripts/medical_slam_table.sh [SEEDS] [OUT]     e.g. scripts/medical_slam_table.sh "3 4 5" runs/ms_table
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
mspipe=${MSPIPE:-$root/build/bin/mspipe}
seeds=${1:-"3 4 5"}
out=${2:-$root/runs/medical_slam_table}
mkdir -p "$out"
# instruments, instrument_spread (-1: the shafts cross the view), filters
configs=("0 1 none" "2 1 none" "2 1 semantic" "2 1 epipolar" "2 1 epipolar,semantic" "4 1 none" "4 1 semantic"
  "4 1 epipolar" "4 1 epipolar,semantic" "3 -1 none" "3 -1 semantic" "3 -1 epipolar" "3 -1 epipolar,semantic")
dir_of() { [ "$2" = 1 ] && echo "i$1_${3//,/+}" || echo "i$1x$2_${3//,/+}"; }
for c in "${configs[@]}"; do
  read -r n sp f <<<"$c"
  for s in $seeds; do
    d="$out/$(dir_of "$n" "$sp" "$f")_s$s"
    [ -f "$d/metrics.json" ] && ! grep -q '"run.status": "interrupted"' "$d/metrics.json" && continue
    rm -rf "$d"
    "$mspipe" run "$root/pipelines/medical_slam_synthetic.yaml" --quiet --out "$d" --set seed="$s" \
      --set instruments="$n" --set instrument_spread="$sp" --set filters="$f" --set max_ate_m=1 >"$d.log" 2>&1 ||
      echo "run $d failed: see $d.log" >&2
  done
done
python3 - "$out" "$seeds" "${configs[@]}" <<'PY'
import json, os, sys
out, seeds, configs = sys.argv[1], sys.argv[2].split(), sys.argv[3:]
print("| instruments (spread) | view covered (mean, max) | filters | ATE mean (worst) over seeds | ATE per seed (mm) | ATE / path | tracked, of all frames, mean (worst) | frames before initialisation, worst |")
print("|---|---|---|---|---|---|---|---|")
for c in configs:
    n, sp, f = c.split()
    name = f"i{n}_{f.replace(',', '+')}" if sp == "1" else f"i{n}x{sp}_{f.replace(',', '+')}"
    label = n if sp == "1" else f"{n} (crossing, {sp})"
    ates, pct, frac, fm, fx, late = [], [], [], [], [], []
    for s in seeds:
        p = os.path.join(out, f"{name}_s{s}", "metrics.json")
        if not os.path.exists(p): continue
        m = json.load(open(p))
        if "ate.ate_rmse_m" not in m: continue
        ates.append(m["ate.ate_rmse_m"] * 1000); pct.append(m["ate.ate_percent_of_length"])
        if "slam.tracked_fraction_all" not in m: sys.exit(f"{p} predates slam.tracked_fraction_all: run it again")
        frac.append(m["slam.tracked_fraction_all"]); late.append(m["slam.frames_before_initialization"]); fm.append(m.get("scene.instrument_fraction_mean", 0)); fx.append(m.get("scene.instrument_fraction_max", 0))
    if not ates: print(f"| {label} | | {f} | no run | | | | |"); continue
    mean = lambda v: sum(v) / len(v)
    print(f"| {label} | {100*mean(fm):.1f} %, {100*max(fx):.1f} % | {f} | {mean(ates):.3f} ({max(ates):.3f}) mm, {len(ates)} seeds | {', '.join(f'{a:.3f}' for a in ates)} | {mean(pct):.2f} % | {100*mean(frac):.1f} % ({100*min(frac):.1f} %) | {max(late):.0f} |")
PY
