// slam.orb's parameters, each bound once to the member it sets
// (option_binder.hpp): the SLAM's options (slam_system.hpp) with their
// defaults, and the stage's own settings (vocabulary, mask, artifact names).
#pragma once

#include <string>

#include "mspipe/option_binder.hpp"
#include "slam_system.hpp"

namespace mspipe::slam {

struct OrbSlamSettings {
  SlamOptions slam;
  std::string vocabulary;  ///< .msvoc; "": the built-in one
  bool use_frame_mask = true;
  std::string load_map_file, save_map_file;
  /// Keep the breathing motions of a loaded map (its points move on the saving
  /// run's clock: right for a replay of that recording); false: its points
  /// start at their rest positions, static until this run's own fit.
  bool load_map_motions = false;
  /// breathing_model in monocular mode runs only with this set: the ray-based fit makes tracking
  /// diverge when the arm's bias drifts more than the tissue breathes (docs/medical-slam.md).
  bool breathing_monocular_experimental = false;
  std::string breathing_model_file = "breathing_model.yaml";
  std::string breathing_plot_file = "breathing_fit.png";
  std::string trajectory_file = "trajectory.tum";
  std::string keyframes_file = "keyframes.tum";
  std::string map_file = "map.ply";
  std::string tracking_file = "tracking.csv";
  std::string semantic_map_file = "semantic_map.ply";
};

/// Declares (spec) or reads (configure) every parameter of slam.orb.
void bind(OptionBinder& b, OrbSlamSettings& s);

}  // namespace mspipe::slam
