// Where slam.orb finds the committed vocabulary: next to the plugin
// (installed or built), else in the source tree the plugin was built from.
// Part of the plugin (it asks where the plugin's own file is).
#pragma once

#include <filesystem>

namespace mspipe::slam {

/// The committed vocabulary's file. Throws ConfigError listing where it looked.
std::filesystem::path builtin_vocabulary();

}  // namespace mspipe::slam
