// Feature-based global registration without an initial guess: ISS keypoints,
// FPFH descriptors, nearest-neighbour matching in feature space (within the
// same label when both clouds are labelled), one-to-one and RANSAC rejection,
// normal agreement in the RANSAC frame, then an SVD estimate on the survivors.
// Both clouds must carry normals (preprocess()) and share a unit.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "mspipe/payloads/point_cloud.hpp"
#include "registration_result.hpp"

namespace mspipe::registration {

struct GlobalOptions {
  double voxel_size = 0.0;              ///< the clouds' voxel size (cloud unit); the radii below are multiples of it
  bool use_iss = true;                  ///< false: every point is a keypoint
  double iss_salient_factor = 6.0;      ///< ISS salient radius / voxel
  double iss_non_max_factor = 4.0;      ///< ISS non-maximum radius / voxel
  int min_keypoints = 100;              ///< fewer ISS keypoints than this: fall back to every point
  double fpfh_radius_factor = 5.0;      ///< FPFH radius / voxel
  bool mutual = false;                  ///< keep only mutual nearest neighbours in feature space
  double ransac_distance_factor = 1.5;  ///< RANSAC inlier distance / voxel
  int ransac_iterations = 50000;
  double normal_max_angle_deg = 45.0;  ///< normal agreement after RANSAC; 0 disables it
  bool use_labels = true;              ///< match only within a label when both clouds are labelled
  int min_inliers = 8;                 ///< fewer surviving correspondences: not converged
  /// Diagnostics only: with a known T_target_source, the message reports the share of true matches per step.
  std::optional<Eigen::Isometry3d> diagnostic_groundtruth;
  std::optional<std::string> validate() const;
};

/// Estimates T_target_source. `converged` is false (with a message) when too
/// few correspondences survive; the best estimate is still returned.
RegistrationResult global_registration(const PointCloud& source, const PointCloud& target,
                                       const GlobalOptions& options);

}  // namespace mspipe::registration
