// Metric scale and world frame of a monocular map from the robot's measured
// camera poses (thesis section 6.1.3).
//
// At initialisation (eq. 6.3): with P_i, P_f the measured poses of the two
// initialisation views, the map is scaled by s = |t(P_i^-1 P_f)| / |t_slam|
// and expressed in the robot's world frame (first view at P_i).
//
// With noisy kinematics (about 1 mm per axis on a da Vinci) and the small
// baseline of an initialisation (a few mm), eq. 6.3 alone gives a scale
// error of tens of percent, so the estimate is then refined: the Sim(3)
// that best maps the keyframes' SLAM camera centres onto their measured
// centres (Umeyama least squares) replaces it whenever its predicted scale
// uncertainty is lower than the current one. Every tracked frame with a
// measured pose contributes (hundreds of poses average the noise down). The
// rotation comes from averaging the measured orientations against the SLAM's
// (well determined even when the camera centres are nearly collinear), then
// scale and translation from the centres by least squares.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "geometry/sim3.hpp"

namespace mspipe::slam {

/// Eq. 6.3. `T_slam_2_1`: the SLAM's second view from the first
/// (x_2 = T_2_1 x_1). Returns 0 when the SLAM translation is zero.
double kinematic_scale(const Eigen::Isometry3d& P_i, const Eigen::Isometry3d& P_f, const Eigen::Isometry3d& T_slam_2_1);

/// Relative standard deviation of eq. 6.3's scale with per-axis position
/// noise `sigma_m` on each measured pose.
double kinematic_scale_relative_std(const Eigen::Isometry3d& P_i, const Eigen::Isometry3d& P_f, double sigma_m);

struct RobotAlignment {
  Sim3 S;  ///< maps SLAM world points into the robot's world: p_robot = S * p_slam
  /// Predicted relative standard deviation of S.s from the measurement noise
  /// and the spread of the camera centres (infinite without spread).
  double scale_relative_std = 0.0;
};

/// Sim(3) (with_scale) or SE(3) from matched camera poses T_world_camera,
/// robot = S * slam: R = chordal mean of R_robot_i R_slam_i^T, then s and t
/// minimising sum |robot_c_i - (s R slam_c_i + t)|^2. `sigma_m`: per-axis
/// noise of the robot positions. nullopt without poses, or with_scale and
/// fewer than 3 poses or no spread (1e-9 m).
std::optional<RobotAlignment> align_to_robot(const std::vector<Eigen::Isometry3d>& slam_T_world_camera,
                                             const std::vector<Eigen::Isometry3d>& robot_T_world_camera,
                                             bool with_scale, double sigma_m);

}  // namespace mspipe::slam
