// Robust rigid estimation from putative point correspondences (feature
// matches): RANSAC over 3-point samples with cheap pre-rejection, one-to-one
// consensus counting and an adaptive iteration count, returning the best few
// distinct hypotheses, each refined by a least-squares (SVD) fit on its
// inliers. Plain Eigen, no PCL: the caller verifies the hypotheses on the
// whole clouds (global_registration.hpp).
//
// Pre-rejection of a sample (before any scoring): its three points must be
// well spread (edges >= min_edge), its source and target triangles must have
// similar edge lengths (ratio >= edge_similarity: a rigid motion keeps
// lengths) and, with normals, the sample's normals must agree under the
// sample's own transform. Normal agreement is thus tested in the frame of each
// hypothesis, so any initial rotation is allowed.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace mspipe::registration {

/// A putative match: source point `source` may be target point `target`.
/// Lower `distance` (feature-space) is better; it orders the one-to-one count.
struct PointMatch {
  int source = 0;
  int target = 0;
  float distance = 0.0f;
};

struct RansacOptions {
  double inlier_distance = 0.0;        ///< a match is an inlier when |T s - t| is below this (> 0)
  int max_iterations = 200000;         ///< samples drawn at most
  int min_iterations = 1000;           ///< samples drawn at least, whatever the confidence says
  double confidence = 0.9999;          ///< stop when an all-inlier sample was drawn with this probability
  double edge_similarity = 0.9;        ///< min ratio of corresponding sample edges, (0, 1]; 0 disables
  double min_edge = 0.0;               ///< sample edges shorter than this are rejected (degenerate samples)
  double normal_max_angle_deg = 45.0;  ///< normals must agree within this under T; 0 disables
  int hypotheses = 5;                  ///< distinct best hypotheses returned
  int refinements = 3;                 ///< inliers -> SVD -> inliers rounds per returned hypothesis
  std::uint64_t seed = 1;              ///< the sampling is deterministic for a seed
  /// Validation: nullopt, or the field, its value and the violated bound.
  std::string validate() const;
};

struct RigidHypothesis {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  int inliers = 0;                  ///< one-to-one inlier matches after refinement
  std::vector<int> inlier_matches;  ///< indices into the match list
};

struct RansacResult {
  std::vector<RigidHypothesis> hypotheses;  ///< best first, pairwise distinct; empty when no sample survived
  int iterations = 0;                       ///< samples drawn
  int scored = 0;                           ///< samples that passed pre-rejection and were scored
};

/// Points and (optionally, empty = none) unit normals of both sets; matches
/// index into them. Throws std::invalid_argument on invalid options or
/// out-of-range indices.
RansacResult ransac_rigid(const std::vector<Eigen::Vector3f>& source,
                          const std::vector<Eigen::Vector3f>& source_normals,
                          const std::vector<Eigen::Vector3f>& target,
                          const std::vector<Eigen::Vector3f>& target_normals, const std::vector<PointMatch>& matches,
                          const RansacOptions& options);

/// Least-squares rigid fit (Umeyama, no scale) of target ~ T source over the
/// given matches. Needs at least 3 non-collinear pairs; else identity.
Eigen::Isometry3d fit_rigid(const std::vector<Eigen::Vector3f>& source, const std::vector<Eigen::Vector3f>& target,
                            const std::vector<PointMatch>& matches, const std::vector<int>& use);

}  // namespace mspipe::registration
