// metadata.yaml of a recording folder (written by sensors.record): the camera
// models, the stereo extrinsics, the depth encoding and the source's parameters.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include <Eigen/Geometry>
#include "mspipe/payloads/camera_model.hpp"

namespace mspipe::sensors {

struct RecordingMetadata {
  CameraModel camera;
  CameraModel camera_right;  ///< when stereo
  Eigen::Isometry3d T_left_right = Eigen::Isometry3d::Identity();
  double depth_scale = 5000.0;  ///< for 16-bit depth; float TIFF depth is in metres
  std::size_t frames = 0;
  std::map<std::string, std::string> source;  ///< free-form description of what was recorded
};

void write_recording_metadata(const std::filesystem::path& file, const RecordingMetadata& meta);
/// Reads folder/metadata.yaml; nothing when the file is absent; DataError when malformed.
std::optional<RecordingMetadata> read_recording_metadata(const std::filesystem::path& folder);

}  // namespace mspipe::sensors
