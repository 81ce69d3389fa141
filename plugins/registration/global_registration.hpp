// Feature-based global registration without an initial guess, after the
// thesis (section 6.1.4) with the radii relative to the voxel size:
//  1. keypoints: ISS (salient 6x, non-maximum 4x voxel; too few: every point);
//  2. FPFH descriptors (5x voxel) over the whole cloud;
//  3. correspondences: the `candidates` nearest neighbours in feature space of
//     each keypoint of the *partial* cloud among the other cloud's (within the
//     same label when both clouds are labelled);
//  4. rejection cascade, in the frame of each hypothesis so that any initial
//     rotation is allowed: RANSAC over 3-point samples pre-rejected by edge
//     length and normal agreement, inliers counted one-to-one
//     (correspondence_ransac.hpp), SVD on each hypothesis's inliers;
//  5. verification: the best few distinct hypotheses are each polished by a
//     short point-to-plane ICP and the one explaining most of the partial
//     cloud wins (fitness within the RANSAC distance, 1.5x voxel).
// The partial cloud is the one that lies (nearly) inside the other: a partial
// view of a complete model, an object in a cluttered scene. With the same
// voxel size on both clouds point counts measure surface area, so by default
// it is the cloud with fewer points.
// Both clouds must carry normals (preprocess()) and share a unit.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "mspipe/payloads/point_cloud.hpp"
#include "registration_result.hpp"

namespace mspipe::registration {

enum class PartialCloud { kAuto, kSource, kTarget };
std::optional<PartialCloud> parse_partial_cloud(const std::string& name);  ///< "auto" | "source" | "target"

struct GlobalOptions {
  double voxel_size = 0.0;          ///< the clouds' voxel size (cloud unit); the radii below are multiples of it
  bool use_iss = true;              ///< false: every point is a keypoint
  double iss_salient_factor = 6.0;  ///< ISS salient radius / voxel
  double iss_non_max_factor = 4.0;  ///< ISS non-maximum radius / voxel
  int min_keypoints = 100;          ///< fewer ISS keypoints than this: fall back to every point
  double fpfh_radius_factor = 5.0;  ///< FPFH radius / voxel
  int candidates = 2;               ///< feature-space neighbours kept per keypoint of the partial cloud
  bool mutual = false;              ///< keep a match only if it is also among the other side's candidates
  PartialCloud partial = PartialCloud::kAuto;
  double ransac_distance_factor = 1.5;  ///< RANSAC inlier distance / voxel (also the fitness distance)
  int ransac_iterations = 200000;       ///< at most; fewer when the confidence is reached
  double ransac_confidence = 0.9999;
  double edge_similarity = 0.9;        ///< sample pre-rejection: min ratio of corresponding edge lengths
  double normal_max_angle_deg = 45.0;  ///< normal agreement under each hypothesis; 0 disables it
  int hypotheses = 8;                  ///< distinct RANSAC hypotheses verified on the whole clouds
  int verify_iterations = 20;          ///< point-to-plane ICP iterations per hypothesis; 0: RANSAC estimate as is
  bool use_labels = true;              ///< match only within a label when both clouds are labelled
  int min_inliers = 8;                 ///< fewer RANSAC inliers: not converged
  double min_fitness = 0.3;            ///< partial cloud's fitness below this: not converged
  std::uint64_t seed = 1;              ///< RANSAC sampling seed (results are deterministic)
  /// Diagnostics only: with a known T_target_source, the message reports the share of true matches and which
  /// hypotheses were right.
  std::optional<Eigen::Isometry3d> diagnostic_groundtruth;
  /// Validation: nullopt, or the field, its value and the violated bound.
  std::string validate() const;
};

/// Estimates T_target_source. `converged` is false (with a message) when too
/// few correspondences survive or the fitness is too low; the best estimate is
/// still returned. `fitness` / `inlier_rmse` are those of the partial cloud's
/// points within ransac_distance_factor x voxel; `inliers` counts the winning
/// hypothesis's RANSAC inliers, `correspondences` the feature matches.
RegistrationResult global_registration(const PointCloud& source, const PointCloud& target,
                                       const GlobalOptions& options);

}  // namespace mspipe::registration
