#!/usr/bin/env bash
# Installs mspipe from the build tree into a temporary prefix, builds
# examples/out-of-tree-plugin against the installed package (find_package),
# and runs its pipeline with the installed mspipe.
set -euo pipefail
build_dir=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

cmake --install "$build_dir" --prefix "$work/prefix" > "$work/install.log"
cmake -S "$source_dir/examples/out-of-tree-plugin" -B "$work/build" -G Ninja \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release > "$work/configure.log" \
  || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/build" > "$work/build.log" || { cat "$work/build.log"; exit 1; }
# Its own tests, written with the installed stage harness.
ctest --test-dir "$work/build" --output-on-failure > "$work/test.log" 2>&1 || { cat "$work/test.log"; exit 1; }
grep -q "100% tests passed, 0 tests failed out of 3" "$work/test.log" || { echo "the example's tests did not run:"; cat "$work/test.log"; exit 1; }

export MSPIPE_PLUGIN_PATH="$work/build/plugins"
"$work/prefix/bin/mspipe" plugins | grep -q "example.scale"
"$work/prefix/bin/mspipe" inspect example.scale | grep -q "factor (real) = 2"
"$work/prefix/bin/mspipe" run "$source_dir/examples/out-of-tree-plugin/scale.yaml" --out "$work/run" --quiet
grep -q '"stats.mean": 9' "$work/run/metrics.json" || { cat "$work/run/metrics.json"; exit 1; }

# The out-of-tree feature filter: listed, inspected, validated with the SLAM, and its parameters checked.
"$work/prefix/bin/mspipe" plugins | grep -q "specular" || { echo "the specular filter is not listed"; exit 1; }
"$work/prefix/bin/mspipe" inspect specular | grep -q "min_grey (int) = 250" || { echo "no min_grey"; exit 1; }
"$work/prefix/bin/mspipe" validate "$source_dir/examples/out-of-tree-plugin/specular_slam.yaml"
sed 's/min_grey: 245/min_grey: 300/' "$source_dir/examples/out-of-tree-plugin/specular_slam.yaml" > "$work/bad_filter.yaml"
set +e
bad=$("$work/prefix/bin/mspipe" validate "$work/bad_filter.yaml" 2>&1)
code=$?
set -e
[ $code -eq 78 ] && grep -q "bad_filter.yaml:7:[0-9]*: error: node 'slam': filters: specular.min_grey: parameter 'min_grey' = 300 is above the maximum 255" <<< "$bad" \
  || { echo "an out-of-range filter parameter was not refused by validate (exit $code):"; echo "$bad"; exit 1; }
"$work/prefix/bin/mspipe" run "$source_dir/examples/out-of-tree-plugin/specular_slam.yaml" --out "$work/run-slam" --quiet
grep -q '"slam.rejected.specular"' "$work/run-slam/metrics.json" || { cat "$work/run-slam/metrics.json"; exit 1; }

# Installed: into PREFIX/lib/mspipe/plugins, found there through MSPIPE_PLUGIN_PATH.
cmake --install "$work/build" --prefix "$work/plugins-prefix" > "$work/install-plugin.log"
[ -f "$work/plugins-prefix/lib/mspipe/plugins/mspipe_example.so" ] \
  || { echo "mspipe_add_plugin installed nothing in lib/mspipe/plugins:"; cat "$work/install-plugin.log"; exit 1; }
MSPIPE_PLUGIN_PATH="$work/plugins-prefix/lib/mspipe/plugins" "$work/prefix/bin/mspipe" plugins | grep -q "example.scale"
# Without a build type the plugin would be unoptimised: the configure step says so.
cmake -S "$source_dir/examples/out-of-tree-plugin" -B "$work/build-debug" -G Ninja \
  -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure-debug.log" 2>&1
grep -q "CMAKE_BUILD_TYPE is not set" "$work/configure-debug.log" \
  || { echo "no warning for a plugin without a build type:"; cat "$work/configure-debug.log"; exit 1; }
echo "out-of-tree plugin: built against the installed package, loaded, run and installed"
