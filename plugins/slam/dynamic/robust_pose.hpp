// The camera pose a geometric dynamic-feature test measures against: robust
// (PnP RANSAC over the frame's map-point matches, so that moving points do
// not bias it) or the tracker's predicted pose.
#pragma once

#include <string>

#include <Eigen/Geometry>

#include "mspipe/slam/feature_filter.hpp"

namespace mspipe::slam {

enum class PoseSource {
  /// PnP RANSAC (EPnP) on the map-point matches, refined by Gauss-Newton on
  /// its inliers; started from the predicted pose instead of RANSAC when that
  /// has a consensus (RobustPoseOptions::prediction_inlier_ratio).
  kPnp,
  kPredicted,  ///< the input's predicted pose (motion model)
  /// The predicted pose when it explains the matches about as well as PnP
  /// (median reprojection error within 1.25 times PnP's + 0.1 px), else PnP;
  /// the predicted pose when PnP fails. Least squares lets a moving minority
  /// shift the PnP pose along its weakly constrained directions (rotation
  /// against translation, with a narrow field of view), which a motion-model
  /// prediction is free of.
  kAuto,
};

/// "pnp", "predicted", "auto"; throws std::invalid_argument otherwise.
PoseSource parse_pose_source(const std::string& text);

struct RobustPoseOptions {
  PoseSource source = PoseSource::kAuto;
  int min_matches = 12;              ///< map-point matches needed for PnP, >= 6
  int iterations = 200;              ///< RANSAC iterations, >= 1
  double ransac_threshold_px = 3.0;  ///< RANSAC inlier distance, > 0
  /// The Gauss-Newton refinement after RANSAC re-selects its inliers twice,
  /// at thresholds falling from ransac_threshold_px to this (px at octave 0,
  /// times scale_factor^octave): moving points just inside the RANSAC
  /// threshold would otherwise pull the pose along its weakly constrained
  /// directions. (0, ransac_threshold_px].
  double refine_threshold_px = 2.0;
  double scale_factor = 1.2;  ///< per-octave growth of the refinement threshold, >= 1
  double confidence = 0.99;   ///< (0, 1)
  /// With a predicted pose under which at least this share of the matches lie
  /// within ransac_threshold_px, PnP skips RANSAC and refines from the
  /// prediction on those inliers (then the same falling thresholds): a pose
  /// that already has a majority consensus is where RANSAC would end, and
  /// RANSAC took most of the filter's time. (0.5, 1]; 1 asks for every match,
  /// which in practice always runs RANSAC.
  double prediction_inlier_ratio = 0.6;
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

struct RobustPose {
  bool valid = false;
  Eigen::Isometry3d T_camera_world = Eigen::Isometry3d::Identity();
  const char* source = "none";       ///< "pnp", "predicted" or "none"
  int matches = 0;                   ///< map-point matches in front of the camera used by PnP
  int inliers = 0;                   ///< PnP inliers (0 for the predicted pose)
  bool pnp_from_prediction = false;  ///< PnP refined from the prediction, RANSAC skipped
  double median_error_px = 0.0;      ///< median reprojection error of the matches under the pose
};

/// The pose for `input` by `options.source`. Not valid when PnP is asked for
/// and fails (too few matches, no consensus) and, for kAuto, no predicted pose
/// is available either. PnP and the median errors use the map-point matches
/// not in input.suspected_dynamic, or all of them when fewer than min_matches
/// remain. Deterministic.
RobustPose robust_pose(const FeatureFilterInput& input, const RobustPoseOptions& options);

}  // namespace mspipe::slam
