// Internal helpers shared by the Ceres back end (bundle_adjustment.cpp,
// pose_graph.cpp): a rigid pose as one 7-double parameter block
// [qx qy qz qw tx ty tz] (Eigen's quaternion order) on the product manifold
// of unit quaternions and R^3, and conversions to and from Eigen.
#pragma once

#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

#include <Eigen/Geometry>

namespace mspipe::slam::detail {

using PoseManifold = ceres::ProductManifold<ceres::EigenQuaternionManifold, ceres::EuclideanManifold<3>>;

inline void pose_to_block(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double* block) {
  Eigen::Quaterniond q(R);
  q.normalize();
  Eigen::Map<Eigen::Vector4d> q_block(block);
  Eigen::Map<Eigen::Vector3d> t_block(block + 4);
  q_block = q.coeffs();
  t_block = t;
}

inline Eigen::Quaterniond block_rotation(const double* block) {
  return Eigen::Quaterniond(block[3], block[0], block[1], block[2]).normalized();
}

inline Eigen::Vector3d block_translation(const double* block) { return Eigen::Vector3d(block[4], block[5], block[6]); }

/// p_camera = R * p + t under a pose block (any scalar: double or ceres::Jet).
template <typename T>
Eigen::Matrix<T, 3, 1> transform_point(const T* block, const Eigen::Matrix<T, 3, 1>& p) {
  const Eigen::Map<const Eigen::Quaternion<T>> q(block);
  const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(block + 4);
  return q * p + t;
}

}  // namespace mspipe::slam::detail
