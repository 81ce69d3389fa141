// Refinement of the similarity between two keyframes from their matched map
// points (after ORB-SLAM's OptimizeSim3), after Sim(3) RANSAC and guided
// matching in loop closing: each match gives two reprojection residuals, the
// point of camera 2 mapped by S_1_2 into image 1 and the point of camera 1
// mapped by S_1_2^-1 into image 2, each whitened by its keypoint's level and
// Huber robust. Two passes; after each, every match is re-tested against the
// chi-square bound in both images and only inliers enter the next pass.
//
// The scale is not left to the reprojections: image 1 sees only t / s and
// image 2 only t, so they fix s through the length of the translation between
// the two cameras, which is tiny when a place is revisited from nearly the
// same viewpoint (a 30 % scale error from 1 px of noise at a 3 mm baseline
// was measured). Each pass holds the scale and re-estimates it afterwards in
// closed form from the matched points themselves (least squares of X1 - t
// against s R X2, weighted by inverse squared depth), as RANSAC does.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "geometry/sim3.hpp"

namespace mspipe::slam {

struct Sim3Match {
  Eigen::Vector3d X1 = Eigen::Vector3d::Zero();  ///< the point in camera 1's frame
  Eigen::Vector3d X2 = Eigen::Vector3d::Zero();  ///< the matched point in camera 2's frame
  Eigen::Vector2d pixel1 = Eigen::Vector2d::Zero(), pixel2 = Eigen::Vector2d::Zero();  ///< undistorted observations
  double inv_sigma2_1 = 1.0, inv_sigma2_2 = 1.0;  ///< 1 / level variance of each observation
};

struct Sim3RefinementOptions {
  double chi2 = 10.0;      ///< outlier bound per image (ORB-SLAM: 10), > 0; also the Huber delta squared
  int iterations = 5;      ///< first pass; the second runs 10 when outliers were removed, else 5; >= 1
  int min_inliers = 10;    ///< below this after the first pass the refinement fails, >= 3
  bool fix_scale = false;  ///< SE(3) (stereo, RGB-D)
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

struct Sim3RefinementResult {
  bool success = false;  ///< at least min_inliers inliers after both passes
  Sim3 S_1_2;
  std::vector<bool> inliers;  ///< per match
  int num_inliers = 0;
};

/// `K`: the intrinsics shared by both keyframes. Matches behind either camera
/// at the initial estimate are outliers. Deterministic; thread-safe. Throws
/// std::invalid_argument for invalid options, a non-finite match or a
/// non-positive weight.
Sim3RefinementResult refine_sim3(const Sim3& S_1_2_initial, const std::vector<Sim3Match>& matches,
                                 const Eigen::Matrix3d& K, const Sim3RefinementOptions& options = {});

}  // namespace mspipe::slam
