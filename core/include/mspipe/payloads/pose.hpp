// Camera poses and trajectories. Convention everywhere: T_world_camera maps
// camera coordinates to world coordinates (camera-to-world, as TUM files).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "mspipe/payload.hpp"

namespace mspipe {

struct StampedPose {
  double timestamp = 0.0;  ///< seconds
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
};

/// One camera pose on a stream (a tracker's output per frame, a robot's
/// kinematic camera pose).
struct CameraPose {
  double timestamp = 0.0;
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  bool valid = true;  ///< false when tracking is lost for this frame
  /// 6x6 covariance (rotation then translation), zero when unknown.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
};

/// A whole trajectory, sorted by time.
struct Trajectory {
  std::vector<StampedPose> poses;
  std::string world_frame = "world";
  /// Whether every frame or only keyframes are listed (the ATE convention to report).
  bool keyframes_only = false;
};

}  // namespace mspipe

MSPIPE_PAYLOAD(mspipe::CameraPose, "mspipe.CameraPose")
MSPIPE_PAYLOAD(mspipe::Trajectory, "mspipe.Trajectory")
