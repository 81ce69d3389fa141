// Two-view triangulation (linear DLT) and ORB-SLAM's acceptance checks for a
// new map point: positive depth in both views, enough parallax, reprojection
// within the chi-square bound of each keypoint's pyramid level, and scale
// consistency.
#pragma once

#include <Eigen/Geometry>

namespace mspipe::slam {

/// Homogeneous DLT; false when the solution is at infinity or degenerate.
/// `T_c1_w`, `T_c2_w` map world points into each camera; pixels undistorted.
bool triangulate_dlt(const Eigen::Matrix3d& K, const Eigen::Isometry3d& T_c1_w, const Eigen::Isometry3d& T_c2_w,
                     const Eigen::Vector2d& x1, const Eigen::Vector2d& x2, Eigen::Vector3d* X_w);

struct TriangulationCheck {
  double min_parallax_cos = 0.9998;  ///< reject rays closer than this cosine (about 1.1 degrees)
  double chi2_threshold = 5.991;     ///< 2-dof, 95 %
  /// Scale consistency: a point twice as far from camera 1 as from camera 2
  /// looks half as large there, so sqrt(sigma2_1 / sigma2_2) (the ratio of
  /// the pyramid scales) should be near distance_2 / distance_1. Rejected when
  /// the two ratios differ by more than this factor (ORB-SLAM: 1.5 x the
  /// pyramid scale factor); <= 0 disables the test.
  double scale_consistency_factor = 1.8;
};

/// Whether the triangulated point passes the checks. `sigma2_1/2`: position
/// variance (px^2) of each observation (its pyramid level's sigma^2).
bool accept_triangulated(const Eigen::Matrix3d& K, const Eigen::Isometry3d& T_c1_w, const Eigen::Isometry3d& T_c2_w,
                         const Eigen::Vector2d& x1, const Eigen::Vector2d& x2, const Eigen::Vector3d& X_w,
                         double sigma2_1, double sigma2_2, const TriangulationCheck& check = {});

/// Cosine of the angle between the two viewing rays of X_w.
double parallax_cosine(const Eigen::Isometry3d& T_c1_w, const Eigen::Isometry3d& T_c2_w, const Eigen::Vector3d& X_w);

}  // namespace mspipe::slam
