// A calibration result: one or more cameras and named rigid transforms
// (stereo extrinsics, hand-eye, board frames), with its error figures.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "mspipe/payload.hpp"
#include "mspipe/payloads/camera_model.hpp"

namespace mspipe {

struct Calibration {
  std::vector<CameraModel> cameras;  ///< left first for a stereo rig
  /// Named transforms, key "to_from" by convention: "cam0_cam1" maps cam1
  /// coordinates to cam0 (the stereo extrinsics), "gripper_camera" a hand-eye.
  std::map<std::string, Eigen::Isometry3d> transforms;
  /// Error figures by name ("rms_left_px", ...).
  std::map<std::string, double> errors;
};

}  // namespace mspipe

MSPIPE_PAYLOAD(mspipe::Calibration, "mspipe.Calibration")
