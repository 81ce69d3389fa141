// Monocular map initialisation from two views (ORB-SLAM's method): a
// homography (normalised DLT) and a fundamental matrix (normalised 8-point)
// estimated in parallel by RANSAC on the same random 8-point sets, each
// re-fitted on its inliers and scored by the chi-square-truncated symmetric
// transfer error (S_H, S_F); the homography is chosen when
// S_H / (S_H + S_F) > threshold (thesis eq. 6.2). The motion is recovered
// from the chosen model (the homography decompositions or the 4 essential
// matrix solutions) and accepted only with enough triangulated points in
// front of both cameras, low reprojection error and enough parallax, and
// only when one solution is clearly better than the others (a planar scene
// seen with a forward motion has two nearly equally good solutions, the
// twofold ambiguity: refused). Deterministic for a seed; thread-safe (each
// call runs the homography on a second thread of its own).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

namespace mspipe::slam {

struct TwoViewOptions {
  double sigma_px = 1.0;           ///< keypoint position noise, > 0
  int ransac_iterations = 200;     ///< >= 1
  double homography_ratio = 0.45;  ///< choose H when S_H/(S_H+S_F) above, in (0, 1)
  double min_parallax_deg = 1.0;   ///< median parallax needed, >= 0
  int min_triangulated = 50;       ///< >= 8
  std::uint64_t seed = 0;          ///< RANSAC sampling
  /// Refine the chosen motion and its points by a two-view bundle adjustment
  /// (first camera fixed, Huber loss) before the final checks: the linear
  /// models leave about a degree of error in the translation direction.
  bool refine = true;
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

struct TwoViewResult {
  enum class Model { kNone, kHomography, kFundamental };
  bool success = false;
  std::string reason;  ///< why it failed, when it did
  Model model = Model::kNone;
  double score_h = 0.0, score_f = 0.0;
  double ratio = 0.0;  ///< S_H / (S_H + S_F)
  /// Second camera from the first: x_2 = T_2_1 * x_1. Translation has unit norm.
  Eigen::Isometry3d T_2_1 = Eigen::Isometry3d::Identity();
  /// One entry per input match: the point in the first camera's frame, valid
  /// where `triangulated` is true.
  std::vector<Eigen::Vector3d> points;
  std::vector<bool> triangulated;
  double parallax_deg = 0.0;  ///< of the accepted reconstruction
  int num_triangulated = 0;
};

/// `x1`, `x2`: matched undistorted pixel positions (same length, >= 8).
TwoViewResult initialize_two_view(const std::vector<cv::Point2f>& x1, const std::vector<cv::Point2f>& x2,
                                  const Eigen::Matrix3d& K, const TwoViewOptions& options);

}  // namespace mspipe::slam
