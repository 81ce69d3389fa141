// Similarity transforms (scale, rotation, translation) and their robust
// estimation from 3D-3D matches (Horn's closed form via Eigen::umeyama inside
// RANSAC), for monocular loop closing where scale drifts.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace mspipe::slam {

struct Sim3 {
  double s = 1.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return s * (R * p) + t; }
  Sim3 operator*(const Sim3& o) const { return {s * o.s, R * o.R, s * (R * o.t) + t}; }
  Sim3 inverse() const {
    const Eigen::Matrix3d Rt = R.transpose();
    return {1.0 / s, Rt, -(Rt * t) / s};
  }
  static Sim3 from_isometry(const Eigen::Isometry3d& T) { return {1.0, T.rotation(), T.translation()}; }
  /// The rigid part with the translation divided by the scale (for camera poses).
  Eigen::Isometry3d to_isometry() const;
};

struct Sim3RansacOptions {
  int iterations = 300;
  double inlier_chi2 = 9.21;  ///< per-point squared reprojection error bound / sigma^2 (2 dof, 99 %)
  int min_inliers = 20;
  bool fix_scale = false;  ///< SE(3) for stereo and RGB-D
  std::uint64_t seed = 0;
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

struct Sim3Result {
  bool success = false;
  Sim3 S_1_2;  ///< maps points of frame 2 into frame 1
  std::vector<bool> inliers;
  int num_inliers = 0;
};

/// Closed-form similarity (or rigid, with fix_scale) between matched point
/// sets, least squares p1 ~ S * p2 (Umeyama). Throws std::invalid_argument
/// with fewer than 3 pairs or sets of different sizes.
Sim3 estimate_sim3(const std::vector<Eigen::Vector3d>& p1, const std::vector<Eigen::Vector3d>& p2, bool fix_scale);

/// RANSAC over matches between two keyframes: points in each camera's frame,
/// their observed pixels in each image and the observation variances (empty:
/// all 1). The inlier test reprojects each point into the other image, as
/// ORB-SLAM does: |pixel - projection|^2 <= inlier_chi2 * sigma2 both ways,
/// in front of both cameras. Minimal sets of 3 (Umeyama), the iteration count
/// adapts to the inlier ratio (99 % confidence), and the best model is re-fitted
/// on its inliers until they settle. success needs min_inliers. Deterministic
/// for a seed, thread-safe. Throws std::invalid_argument for mismatched sizes,
/// non-finite input or a non-positive sigma2. With fewer than 3 (or
/// min_inliers) matches: no success, no throw.
Sim3Result estimate_sim3_ransac(const std::vector<Eigen::Vector3d>& points_c1,
                                const std::vector<Eigen::Vector3d>& points_c2,
                                const std::vector<Eigen::Vector2d>& pixels_1,
                                const std::vector<Eigen::Vector2d>& pixels_2, const std::vector<double>& sigma2_1,
                                const std::vector<double>& sigma2_2, const Eigen::Matrix3d& K,
                                const Sim3RansacOptions& options);

}  // namespace mspipe::slam
