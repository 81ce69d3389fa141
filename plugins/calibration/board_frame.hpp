// The thesis's common ("world") frame from reference points (eq. 3.5-3.7):
// the centroid c of the ordered points on the board, the plane normal n from
// the SVD of [p_1 - c, ..., p_n - c], its sign from the point above the board
// (u = sign(n . n_d) n, n_d = (p_above - c) / |p_above - c|), then the versors
// l = u x (p_1 - c) / |p_1 - c| and f = l x u. The frame's axes are f, l, u
// (x, y, z) and its origin is c, expressed in the coordinates of the points
// (a robot's base frame for touched points, a camera frame for seen points).
//
// Without a point above the board the sign follows the ordering of the points:
// u points to the side from which p_1, p_2, ... run counter-clockwise around c.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "mspipe/payload.hpp"

namespace mspipe::calibration {

/// Bad input to a frame or point-based hand-eye computation (too few points,
/// collinear points, a point above the board that lies on it, mismatched sets).
class FrameError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Ordered reference points on the board and, optionally, one point above it.
struct ReferencePoints {
  std::vector<Eigen::Vector3d> on_board;  ///< ordered as on the board, at least 3, not collinear
  std::optional<Eigen::Vector3d> above;   ///< on the side the frame's z axis must point to
  std::string frame;                      ///< whose coordinates these are ("camera", "psm1_base", ...)
  std::string unit = "mm";
  double timestamp = 0.0;
};

struct BoardFrame {
  /// Maps board-frame coordinates to the points' coordinates: columns f, l, u and the centroid.
  Eigen::Isometry3d T_points_board = Eigen::Isometry3d::Identity();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< u, the frame's z axis
  /// Signed distance of each on-board point from the fitted plane (same unit as the points).
  std::vector<double> plane_residuals;
  double plane_rms = 0.0;
  /// Smallest over middle singular value of the centred points: near 0 means nearly collinear.
  double planarity_ratio = 0.0;
  /// Height of the point above the board over the fitted plane (NaN without one).
  double above_height = 0.0;
};

struct BoardFrameOptions {
  /// Points whose second singular value is below this fraction of the first are collinear.
  double min_spread_ratio = 1e-3;
  /// The point above must be at least this fraction of the points' RMS radius off the plane.
  double min_above_ratio = 1e-2;
};

/// The frame of eq. 3.5-3.7. Throws FrameError for fewer than 3 points, (nearly)
/// collinear or coincident points, a non-finite coordinate, a first point at the
/// centroid, or a point above that lies in the plane.
BoardFrame board_frame(const ReferencePoints& points, const BoardFrameOptions& options = {});

/// Throws FrameError unless `points` has at least 3 finite points that span a plane
/// (`what` names the set in the message).
void check_spanning_points(const std::vector<Eigen::Vector3d>& points, const std::string& what,
                           double min_spread_ratio = 1e-3);

}  // namespace mspipe::calibration

MSPIPE_PAYLOAD(mspipe::calibration::ReferencePoints, "calibration.ReferencePoints")
