// The thesis's point-based hand-eye (section 3.2) and its least-squares
// (Umeyama) refinement, as plain functions.
//
// Frames and conventions. T_a_b maps coordinates in frame b to frame a
// (p_a = T_a_b p_b); "camera-to-robot-base" is T_base_camera.
//   world  : the board frame of board_frame.hpp (origin at the centroid of the
//            reference points, z along the normal towards the point above,
//            x, y from the first point).
//   base   : the robot's base frame; the touched points are the arm's tip
//            positions (tool offsets already removed) in it.
//   camera : the camera frame; the seen points are the same physical
//            reference points, in the same order, in it (e.g. from the ArUco
//            marker pose and the board's known radius, aruco_board.hpp).
//   hand   : the arm's end effector the camera is mounted on (the ECM), whose
//            pose T_base_hand at the moment the camera saw the points is known.
// The point-based method (eq. 3.5-3.7 on both sets):
//   T_base_world   = board_frame(touched)      T_camera_world = board_frame(seen)
//   T_base_camera  = T_base_world T_camera_world^-1
//   T_hand_camera  = T_base_hand^-1 T_base_camera   (the thesis's T_ecm^cam)
// The Umeyama refinement fits T_base_camera to all on-board correspondences in
// the least-squares sense (Eigen::umeyama, no scale) instead of trusting p_1 for
// the in-plane rotation. The points above the board are NOT correspondences
// (the arm's is wherever the arm was lifted to): they only fix the normal's sign
// and are left out of the fit and the residuals.
//
// Residuals are per on-board point: |T_base_camera p_camera_i - p_base_i|, in
// the points' unit (mm in the simulations).
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "board_frame.hpp"

namespace mspipe::calibration {

struct PointHandEye {
  Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();
  /// Only when T_base_hand was given: the camera in the hand (end-effector) frame.
  std::optional<Eigen::Isometry3d> T_hand_camera;
  Eigen::Isometry3d T_base_world = Eigen::Isometry3d::Identity();    ///< the board frame from the touched points
  Eigen::Isometry3d T_camera_world = Eigen::Isometry3d::Identity();  ///< the board frame from the seen points
  std::vector<double> residuals;  ///< per on-board point, |T_base_camera p_camera - p_base|
  double rms = 0.0;
  double max = 0.0;
};

/// The thesis's method: a board frame from each set, composed. `touched` and `seen`
/// must hold the same number of on-board points (>= 3, not collinear) in the same
/// order; their `above` points fix the sign of each normal (without them, the
/// ordering does). Throws FrameError on bad input.
PointHandEye point_handeye(const ReferencePoints& touched, const ReferencePoints& seen,
                           const std::optional<Eigen::Isometry3d>& T_base_hand = std::nullopt,
                           const BoardFrameOptions& options = {});

/// The least-squares refinement: T_base_camera = argmin sum |T p_camera_i - p_base_i|^2
/// (Eigen::umeyama). T_base_world is still the touched points' board frame and
/// T_camera_world = T_base_camera^-1 T_base_world (so that world is shared).
/// Throws FrameError on bad input.
PointHandEye point_handeye_umeyama(const ReferencePoints& touched, const ReferencePoints& seen,
                                   const std::optional<Eigen::Isometry3d>& T_base_hand = std::nullopt,
                                   const BoardFrameOptions& options = {});

/// The rigid least-squares fit T_dst_src of two ordered point sets (Eigen::umeyama,
/// no scale); throws FrameError for mismatched sizes, fewer than 3 or collinear points.
Eigen::Isometry3d fit_rigid(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst);

/// Per-point |T p_src_i - p_dst_i|.
std::vector<double> point_residuals(const Eigen::Isometry3d& T_dst_src, const std::vector<Eigen::Vector3d>& src,
                                    const std::vector<Eigen::Vector3d>& dst);

}  // namespace mspipe::calibration
