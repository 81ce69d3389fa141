#!/usr/bin/env bash
# Installs what is needed, builds, and runs every test.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
build=${BUILD_DIR:-$root/build}
cd "$build"
ctest --output-on-failure --parallel "${JOBS:-2}" --timeout 900
# Then every reader under libFuzzer for a bounded time (FUZZ_SECONDS each; scripts/fuzz.sh).
"$root/scripts/fuzz.sh" "${FUZZ_SECONDS:-30}"
