// A frame's pose from its map-point matches, shared by tracking and
// relocalisation: pose optimisation from a prior pose (bundle_adjustment.hpp's
// optimize_pose), and, without a usable prior, PnP RANSAC (pnp_solver.hpp)
// followed by that optimisation on the PnP inliers.
//
// All functions read map points: hold Map::mutex().
#pragma once

#include <vector>

#include "geometry/pnp_solver.hpp"
#include "tracking/map.hpp"
#include "tracking/slam_frame.hpp"

namespace mspipe::slam {

/// Optimises the frame's pose (starting from its current one) against its
/// matched map points; sets the pose and frame.outliers, returns the number of
/// inliers (0 with fewer than 3 matches, the pose then unchanged).
int optimize_frame_pose(SlamFrame& frame);

/// Drops the outliers of the last optimisation from frame.points and clears
/// frame.outliers.
void drop_pose_outliers(SlamFrame& frame);

struct PnpPoseResult {
  int correspondences = 0;  ///< valid (not bad) map points among the matches
  bool pnp_success = false;
  int inliers = 0;  ///< after the pose optimisation, 0 when PnP failed
};

/// Pose of `frame` from `matches` (one map point or null per feature) with no
/// prior: PnP RANSAC on the matches, then optimize_frame_pose on its inliers
/// and drop_pose_outliers. When PnP succeeds, frame.points holds the inliers
/// left and the pose is set; otherwise (also with fewer than
/// `min_correspondences` valid matches, then PnP is not tried) the frame is
/// left untouched.
PnpPoseResult pose_from_matches_by_pnp(SlamFrame& frame, const std::vector<MapPointPtr>& matches,
                                       int min_correspondences, const PnpOptions& options);

}  // namespace mspipe::slam
