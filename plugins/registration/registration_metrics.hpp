// Errors of an estimated rigid transform against ground truth (Eigen only).
#pragma once

#include <vector>

#include <Eigen/Geometry>

namespace mspipe::registration {

/// Angle of R_est^T R_gt, in degrees.
double rotation_error_deg(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& groundtruth);
/// |t_est - t_gt|, in the transforms' unit.
double translation_error(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& groundtruth);
/// Target registration error: RMS of |T_est p - T_gt p| over `points` (model frame).
double tre_rmse(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& groundtruth,
                const std::vector<Eigen::Vector3d>& points);

}  // namespace mspipe::registration
