// Internal to the Ceres back end (and its tests): the reprojection residual
// of one observation with analytic Jacobians.
#pragma once

#include <cmath>

#include <ceres/cost_function.h>

#include "geometry/bundle_adjustment.hpp"
#include "geometry/ceres_pose.hpp"

namespace mspipe::slam::detail {

inline bool is_stereo(const Observation& o) { return !std::isnan(o.right_u); }

/// Whitened residual of an observation (u, v, u_right NaN for mono, weight =
/// sqrt(inv_sigma2)) at a pose block and world point; false when the point is
/// not in front of the camera.
inline bool reprojection_residual(double u_obs, double v_obs, double u_right, double weight, const PinholeIntrinsics& k,
                                  const double* pose, const Eigen::Vector3d& p_w, double* r) {
  const Eigen::Vector3d p = transform_point(pose, p_w);
  if (!(p.z() > 0)) return false;
  const double inv_z = 1.0 / p.z();
  const double u = k.fx * p.x() * inv_z + k.cx;
  r[0] = weight * (u - u_obs);
  r[1] = weight * (k.fy * p.y() * inv_z + k.cy - v_obs);
  if (!std::isnan(u_right)) r[2] = weight * (u - k.bf * inv_z - u_right);
  return true;
}

/// Whitened reprojection residual of one observation, (u, v) and for stereo
/// the right image's u = u - bf / z, with analytic Jacobians (4-5x faster
/// than automatic differentiation, which dominated the local BA's time).
/// Parameter blocks: the camera pose [qx qy qz qw tx ty tz] and, unless the
/// point is fixed, the world point. The Jacobian is with respect to the
/// ambient quaternion coefficients; Ceres multiplies it by the manifold's.
class ReprojectionCost final : public ceres::CostFunction {
 public:
  ReprojectionCost(const Observation& o, const PinholeIntrinsics& k, const Eigen::Vector3d* fixed_point = nullptr)
      : u_(o.pixel.x()),
        v_(o.pixel.y()),
        u_right_(o.right_u),
        weight_(std::sqrt(o.inv_sigma2)),
        k_(k),
        point_fixed_(fixed_point != nullptr),
        fixed_point_(fixed_point ? *fixed_point : Eigen::Vector3d::Zero()),
        offset_(o.point_offset) {
    set_num_residuals(is_stereo(o) ? 3 : 2);
    mutable_parameter_block_sizes()->push_back(7);
    if (!point_fixed_) mutable_parameter_block_sizes()->push_back(3);
  }

  /// The residual at a pose and point; false when the point is not in front.
  bool residual(const double* pose, const Eigen::Vector3d& p_w, double* r) const {
    return reprojection_residual(u_, v_, u_right_, weight_, k_, pose, p_w, r);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* pose = parameters[0];
    // The observed point: the estimated one displaced to the observation's time.
    const Eigen::Vector3d p_w =
        Eigen::Map<const Eigen::Vector3d>(point_fixed_ ? fixed_point_.data() : parameters[1]) + offset_;
    // Behind the camera the projection is meaningless; failing makes Ceres
    // reject the step (the starting point is checked before solving).
    if (!residual(pose, p_w, residuals)) return false;
    if (jacobians == nullptr || (jacobians[0] == nullptr && (point_fixed_ || jacobians[1] == nullptr))) return true;

    const Eigen::Quaterniond q(pose[3], pose[0], pose[1], pose[2]);
    const Eigen::Matrix3d R = q.toRotationMatrix();
    const Eigen::Vector3d p = R * p_w + Eigen::Vector3d(pose[4], pose[5], pose[6]);
    const double inv_z = 1.0 / p.z(), inv_z2 = inv_z * inv_z;
    const int rows = num_residuals();
    // d(residual) / d(point in the camera frame), whitened.
    Eigen::Matrix<double, 3, 3> D = Eigen::Matrix3d::Zero();
    D(0, 0) = weight_ * k_.fx * inv_z;
    D(0, 2) = -weight_ * k_.fx * p.x() * inv_z2;
    D(1, 1) = weight_ * k_.fy * inv_z;
    D(1, 2) = -weight_ * k_.fy * p.y() * inv_z2;
    D(2, 0) = D(0, 0);
    D(2, 2) = D(0, 2) + weight_ * k_.bf * inv_z2;

    if (jacobians[0] != nullptr) {
      // R(q) p = (w^2 - v.v) p + 2 (v.p) v + 2 w (v x p) for a unit q = (v, w):
      // its derivative in the coefficients (x, y, z, w).
      const Eigen::Vector3d v(q.x(), q.y(), q.z());
      const double w = q.w();
      Eigen::Matrix<double, 3, 4> dq;
      Eigen::Matrix3d skew_p;
      skew_p << 0, -p_w.z(), p_w.y(), p_w.z(), 0, -p_w.x(), -p_w.y(), p_w.x(), 0;
      dq.leftCols<3>() = -2.0 * p_w * v.transpose() + 2.0 * v.dot(p_w) * Eigen::Matrix3d::Identity() +
                         2.0 * v * p_w.transpose() - 2.0 * w * skew_p;
      dq.col(3) = 2.0 * w * p_w + 2.0 * v.cross(p_w);
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor>> J(jacobians[0], rows, 7);
      J.leftCols<4>() = D.topRows(rows) * dq;
      J.rightCols<3>() = D.topRows(rows);
    }
    if (!point_fixed_ && jacobians[1] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> J(jacobians[1], rows, 3);
      J = D.topRows(rows) * R;
    }
    return true;
  }

 private:
  double u_, v_, u_right_, weight_;
  PinholeIntrinsics k_;
  bool point_fixed_;
  Eigen::Vector3d fixed_point_;
  Eigen::Vector3d offset_;
};

}  // namespace mspipe::slam::detail
