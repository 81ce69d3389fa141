// SLAM: slam.orb (monocular, stereo and RGB-D visual SLAM with kinematic scale,
// dynamic-feature filters and the breathing-motion model) and its tools.
#include "mspipe/plugin.hpp"
#include "dynamic/builtin_filters.hpp"

MSPIPE_PLUGIN("slam", MSPIPE_VERSION_STRING)

namespace {
// The built-in dynamic-feature filters register when the plugin loads (and
// unregister when it unloads), so that `mspipe plugins` and `mspipe inspect`
// list them beside the filters other plugins add.
[[maybe_unused]] const bool builtin_filters_registered = (mspipe::slam::register_builtin_filters(), true);
}  // namespace
