#!/usr/bin/env bash
# Installs what is needed, builds, and runs the demo pipeline.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
build=${BUILD_DIR:-$root/build}
"$build/bin/mspipe" run "$root/pipelines/demo.yaml" --out "$root/runs/demo"
echo
echo "metrics:   $root/runs/demo/metrics.json"
echo "artifacts: $(ls "$root/runs/demo" | tr '\n' ' ')"
