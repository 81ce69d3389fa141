// The thesis's "SARAScope 3D" fusion (section 2.8.3): ToF depth becomes 3D
// points, each point is moved into both colour cameras by their extrinsics and
// takes its colour from a camera that actually sees it. Visibility is decided
// per camera with a z-buffer of the projected ToF points themselves, so a
// point hidden behind nearer tissue (or a tool) in the left image takes the
// right camera's colour, and the other way round.
#pragma once

#include <opencv2/core.hpp>

#include "mspipe/payloads/camera_model.hpp"
#include "mspipe/payloads/point_cloud.hpp"

namespace mspipe::sensors {

struct ColourCamera {
  cv::Mat image;                                                   ///< CV_8UC3 BGR (or CV_8UC1 grey)
  CameraModel model;                                               ///< pinhole, distortion-free (rectify first)
  Eigen::Isometry3d T_camera_tof = Eigen::Isometry3d::Identity();  ///< maps ToF points into this camera
};

struct FusionOptions {
  /// A point is visible in a camera when its depth is within this of the
  /// nearest point projected to the same pixel neighbourhood (metres).
  double visibility_tolerance_m = 0.005;
  /// Half-size of the square each point covers in a camera's z-buffer (the
  /// ToF is sparser than the colour images, so points are splatted).
  int splat_radius_px = 1;
  bool keep_uncoloured = false;  ///< keep points no camera sees (grey)
};

struct FusionStats {
  std::size_t points = 0, from_left = 0, from_right = 0, from_both = 0, uncoloured = 0;
};

/// Fuses one ToF depth image (CV_32FC1 metres, 0 or NaN invalid) with two
/// colour cameras. The cloud is in the left camera's frame.
PointCloud fuse_tof_stereo(const cv::Mat& tof_depth, const CameraModel& tof, const ColourCamera& left,
                           const ColourCamera& right, const FusionOptions& options, FusionStats* stats = nullptr);

/// A 4x4 from "x y z roll pitch yaw" (metres, degrees; R = Rz(yaw) Ry(pitch) Rx(roll)) or 16 row-major numbers.
Eigen::Isometry3d transform_from_numbers(const std::vector<double>& numbers);

}  // namespace mspipe::sensors
