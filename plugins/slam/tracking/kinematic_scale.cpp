#include "tracking/kinematic_scale.hpp"

#include <cmath>
#include <limits>

#include <Eigen/Geometry>
#include <Eigen/SVD>

namespace mspipe::slam {

double kinematic_scale(const Eigen::Isometry3d& P_i, const Eigen::Isometry3d& P_f,
                       const Eigen::Isometry3d& T_slam_2_1) {
  const double measured = (P_i.inverse() * P_f).translation().norm();
  const double slam = T_slam_2_1.translation().norm();  // |t_21| = |t_12|
  return slam > 0 ? measured / slam : 0.0;
}

double kinematic_scale_relative_std(const Eigen::Isometry3d& P_i, const Eigen::Isometry3d& P_f, double sigma_m) {
  const double baseline = (P_f.translation() - P_i.translation()).norm();
  // The difference of two noisy positions has sqrt(2) sigma per axis; its
  // component along the baseline is what changes the length.
  return baseline > 0 ? std::sqrt(2.0) * sigma_m / baseline : std::numeric_limits<double>::infinity();
}

std::optional<RobotAlignment> align_to_robot(const std::vector<Eigen::Isometry3d>& slam_T_world_camera,
                                             const std::vector<Eigen::Isometry3d>& robot_T_world_camera,
                                             bool with_scale, double sigma_m) {
  const std::size_t n = slam_T_world_camera.size();
  if (n == 0 || robot_T_world_camera.size() != n || (with_scale && n < 3)) return std::nullopt;
  // Rotation: the chordal L2 mean of the per-pose rotations robot <- slam.
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d mean_slam = Eigen::Vector3d::Zero(), mean_robot = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    sum += robot_T_world_camera[i].linear() * slam_T_world_camera[i].linear().transpose();
    mean_slam += slam_T_world_camera[i].translation();
    mean_robot += robot_T_world_camera[i].translation();
  }
  mean_slam /= static_cast<double>(n);
  mean_robot /= static_cast<double>(n);
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
  RobotAlignment a;
  a.S.R = svd.matrixU() * D * svd.matrixV().transpose();
  double spread2 = 0.0, dot = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d x = a.S.R * (slam_T_world_camera[i].translation() - mean_slam);
    const Eigen::Vector3d y = robot_T_world_camera[i].translation() - mean_robot;
    spread2 += x.squaredNorm();
    dot += x.dot(y);
  }
  if (with_scale) {
    if (!(spread2 > 1e-18) || !(dot > 0)) return std::nullopt;
    a.S.s = dot / spread2;
  }
  a.S.t = mean_robot - a.S.s * (a.S.R * mean_slam);
  // s = sum <y_i, x_i> / sum |x_i|^2 (centred): its variance is
  // sigma^2 / sum |x_i|^2 from the robot positions' noise; relative to s that
  // is sigma / (s sqrt(sum |x_i|^2)).
  const double spread_robot = a.S.s * std::sqrt(spread2);
  a.scale_relative_std = spread_robot > 0 ? sigma_m / spread_robot : std::numeric_limits<double>::infinity();
  return a;
}

}  // namespace mspipe::slam
