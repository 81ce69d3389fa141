// Absolute pose from 2D-3D correspondences by RANSAC (EPnP minimal sets from
// OpenCV, refined on the inliers), for relocalisation and map localisation.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace mspipe::slam {

struct PnpOptions {
  int iterations = 300;
  double reprojection_px = 5.991;  ///< inlier threshold (squared error / sigma^2 bound, px^2 at level 0)
  int min_inliers = 15;
  double confidence = 0.99;
  std::uint64_t seed = 0;
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

struct PnpResult {
  bool success = false;
  Eigen::Isometry3d T_camera_world = Eigen::Isometry3d::Identity();
  std::vector<bool> inliers;
  int num_inliers = 0;
};

/// `points_w` and `pixels` (undistorted) of the same length; `sigma2` per
/// correspondence (empty: all 1). Minimal sets of 5 are solved by EPnP
/// (OpenCV), scored by the chi-square test reprojection_px * sigma2 (and
/// positive depth), the iteration count adapts to the inlier ratio with
/// `confidence`, and the best pose is refined by Levenberg-Marquardt on its
/// inliers. success needs min_inliers inliers. Deterministic for a seed,
/// thread-safe. Throws std::invalid_argument for mismatched sizes, non-finite
/// input or a non-positive sigma2.
PnpResult solve_pnp_ransac(const std::vector<Eigen::Vector3d>& points_w, const std::vector<Eigen::Vector2d>& pixels,
                           const Eigen::Matrix3d& K, const std::vector<double>& sigma2, const PnpOptions& options);

}  // namespace mspipe::slam
