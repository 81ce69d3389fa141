// A calibrated camera: pinhole intrinsics, lens distortion and image size.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "mspipe/payload.hpp"

namespace mspipe {

struct CameraModel {
  enum class Distortion {
    kNone,
    kRadialTangential,  ///< OpenCV's k1 k2 p1 p2 [k3 [k4 k5 k6]]
    kEquidistant,       ///< OpenCV fisheye k1 k2 k3 k4
  };

  int width = 0;  ///< pixels
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< pixels
  Distortion distortion_model = Distortion::kNone;
  std::vector<double> distortion;  ///< coefficients in OpenCV's order

  bool valid() const { return width > 0 && height > 0 && fx > 0 && fy > 0; }
  Eigen::Matrix3d K() const {
    Eigen::Matrix3d k;
    k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
    return k;
  }
  /// Pinhole projection of a point in the camera frame (z forward), no distortion.
  Eigen::Vector2d project(const Eigen::Vector3d& p) const { return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy}; }
  /// The point at `depth` along the ray through pixel (u, v), no distortion.
  Eigen::Vector3d unproject(double u, double v, double depth) const {
    return {(u - cx) / fx * depth, (v - cy) / fy * depth, depth};
  }
};

}  // namespace mspipe

MSPIPE_PAYLOAD(mspipe::CameraModel, "mspipe.CameraModel")
