// Two-view initialisation beside independently moving objects (issue 23). An
// instrument that moves on its own and covers a large part of the view from
// the first frame is a second rigid motion among the matches; a single
// H/F RANSAC takes whichever motion has most inliers, and a map built on the
// instrument's motion is a map of the instrument. This separates the matches
// into several motions (sequential RANSAC: the two-view initialiser on all
// matches, then again on what its motion left, ...) and chooses the one that is
// the camera's motion relative to the tissue:
//  - with the arm's poses of both views (kinematics), the motion whose
//    rotation is nearest the arm's relative rotation (the translation
//    direction is only reported: at small parallax it is poorly constrained);
//  - without, the motion whose inliers spread over the view (tissue fills the
//    view around an instrument, an instrument is one compact region), and a
//    map whose inliers sit on one compact region while another motion spreads
//    wider is refused.
// The result is the chosen motion's TwoViewResult over all the input matches
// (points and `triangulated` only for that motion's inliers).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "geometry/two_view_initializer.hpp"

namespace mspipe::slam {

struct MultiMotionOptions {
  TwoViewOptions two_view;
  int max_motions = 3;  ///< motions looked for, >= 1 (1: the plain two-view initialiser)
  /// A further motion is looked for while this share of the matches (and at
  /// least two_view.min_triangulated) is left unexplained; in (0, 1).
  double min_motion_fraction = 0.1;
  /// With kinematics: largest rotation (deg) between the chosen motion and the
  /// arm's relative pose, else refused (also when only one motion is found); > 0.
  double max_kinematic_rotation_deg = 3.0;
  /// Without kinematics: the share of the view the chosen motion's inliers must
  /// cover (convex hull area over image area), in [0, 1]; a motion below it
  /// while another covers more is an object's, and refused.
  double min_view_coverage = 0.25;
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

struct MotionHypothesis {
  TwoViewResult two_view;                 ///< over this hypothesis' own input subset
  std::vector<int> inliers;               ///< indexes into the caller's matches (triangulated points)
  double view_coverage = 0.0;             ///< convex hull of the inliers in view 2 over the image area
  double kinematic_rotation_deg = -1.0;   ///< rotation apart from the arm's relative pose; -1 without kinematics
  double kinematic_direction_deg = -1.0;  ///< of the translation directions; -1 without (or no translation)
};

struct MultiMotionResult {
  bool success = false;
  std::string reason;  ///< why it failed, when it did
  /// The chosen motion, over every input match (points and triangulated set only on its inliers).
  TwoViewResult chosen;
  int chosen_index = -1;                  ///< into motions
  std::vector<MotionHypothesis> motions;  ///< in the order found (most inliers first)
};

/// `x1`, `x2`: matched undistorted pixels; `image_size` for the coverage;
/// `T_2_1_kinematic`: the arm's relative camera pose (x_2 = T * x_1), when known.
MultiMotionResult initialize_two_view_multi_motion(const std::vector<cv::Point2f>& x1,
                                                   const std::vector<cv::Point2f>& x2, const Eigen::Matrix3d& K,
                                                   const cv::Size& image_size, const MultiMotionOptions& options,
                                                   const std::optional<Eigen::Isometry3d>& T_2_1_kinematic = {});

}  // namespace mspipe::slam
