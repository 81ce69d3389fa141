// SLAM: slam.orb (monocular, stereo and RGB-D visual SLAM with kinematic scale,
// dynamic-feature filters and the breathing-motion model) and its tools.
#include "mspipe/plugin.hpp"
#include "dynamic/filter_catalog.hpp"

MSPIPE_PLUGIN("slam", MSPIPE_VERSION_STRING)

// The built-in dynamic-feature filters, registered with the plugin's stages
// beside the filters other plugins add (mspipe plugins, mspipe inspect).
namespace {
const mspipe::ExtensionListAppender builtin_filters{mspipe::slam::builtin_filter_extensions()};
}  // namespace
