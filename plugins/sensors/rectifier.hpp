// Removes lens distortion from frames (mono), or rectifies stereo pairs so
// that epipolar lines are image rows. Built once from the camera models, then
// applied per frame with precomputed maps (cv::remap).
#pragma once

#include <optional>

#include <opencv2/core.hpp>

#include "mspipe/payloads/calibration.hpp"
#include "mspipe/payloads/frame.hpp"

namespace mspipe::sensors {

class Rectifier {
 public:
  /// Undistortion of one camera; the output keeps the camera matrix.
  explicit Rectifier(const CameraModel& camera);
  /// Stereo rectification; `T_left_right` maps right-camera points to the left camera.
  Rectifier(const CameraModel& left, const CameraModel& right, const Eigen::Isometry3d& T_left_right);

  /// The frame with remapped images (linear for colour, nearest for depth,
  /// masks and labels) and distortion-free camera models.
  Frame apply(const Frame& frame) const;

  const CameraModel& left_output() const { return left_out_; }
  /// Rotation of the rectified left camera relative to the original one
  /// (x_rect = R x_raw; identity for mono undistortion). Poses given for the
  /// original camera become T_world_rect = T_world_raw * R^T.
  const Eigen::Matrix3d& R_left_rect_raw() const { return R1_; }
  const CameraModel& right_output() const { return right_out_; }

 private:
  cv::Mat map1x_, map1y_, map2x_, map2y_;
  CameraModel left_out_, right_out_;
  Eigen::Isometry3d T_left_right_out_ = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d R1_ = Eigen::Matrix3d::Identity();
  bool stereo_ = false;
};

}  // namespace mspipe::sensors
