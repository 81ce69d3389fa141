#include "board_frame.hpp"

#include <cmath>
#include <sstream>

#include <Eigen/SVD>

namespace mspipe::calibration {
namespace {

std::string describe(const Eigen::Vector3d& p) {
  std::ostringstream ss;
  ss << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return ss.str();
}

}  // namespace

void check_spanning_points(const std::vector<Eigen::Vector3d>& points, const std::string& what,
                           double min_spread_ratio) {
  if (points.size() < 3)
    throw FrameError(what + ": " + std::to_string(points.size()) + " point(s); at least 3 are needed to fit a plane");
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite()) throw FrameError(what + ": point " + std::to_string(i) + " is not finite");
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : points) c += p;
  c /= static_cast<double>(points.size());
  Eigen::Matrix3Xd A(3, points.size());
  for (std::size_t i = 0; i < points.size(); ++i) A.col(static_cast<Eigen::Index>(i)) = points[i] - c;
  const Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(A);
  const Eigen::Vector3d s = svd.singularValues();
  if (!(s(0) > 1e-12 * (1.0 + c.norm())))
    throw FrameError(what + ": all " + std::to_string(points.size()) + " points coincide at " + describe(c));
  if (s(1) < min_spread_ratio * s(0))
    throw FrameError(what + ": the " + std::to_string(points.size()) +
                     " points are collinear (they do not span a plane; spread ratio " + std::to_string(s(1) / s(0)) +
                     ")");
}

BoardFrame board_frame(const ReferencePoints& points, const BoardFrameOptions& options) {
  const auto& P = points.on_board;
  check_spanning_points(P, "board frame", options.min_spread_ratio);
  const auto n = P.size();
  BoardFrame out;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : P) c += p;
  c /= static_cast<double>(n);  // eq. 3.6
  Eigen::Matrix3Xd A(3, n);     // eq. 3.7
  for (std::size_t i = 0; i < n; ++i) A.col(static_cast<Eigen::Index>(i)) = P[i] - c;
  const Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(A, Eigen::ComputeFullU);
  Eigen::Vector3d normal = svd.matrixU().col(2);
  const Eigen::Vector3d s = svd.singularValues();
  out.planarity_ratio = s(2) / s(1);
  const double radius = s(0) / std::sqrt(static_cast<double>(n));  // RMS spread, for scale-free tolerances

  double sign = 0.0;
  out.above_height = std::nan("");
  if (points.above) {
    if (!points.above->allFinite()) throw FrameError("board frame: the point above the board is not finite");
    const double h = normal.dot(*points.above - c);
    if (std::abs(h) < options.min_above_ratio * radius)
      throw FrameError("board frame: the point above the board " + describe(*points.above) +
                       " lies in the board's plane (height " + std::to_string(h) +
                       "); it cannot fix the normal's sign");
    sign = h > 0 ? 1.0 : -1.0;
    out.above_height = std::abs(h);
  } else {
    // The ordering: the points run counter-clockwise seen from the tip of u.
    Eigen::Vector3d winding = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < n; ++i) winding += (P[i] - c).cross(P[(i + 1) % n] - c);
    const double w = normal.dot(winding);
    if (std::abs(w) < 1e-6 * radius * radius)
      throw FrameError(
          "board frame: the ordering of the points does not wind around their centroid; give the point "
          "above the board to fix the normal's sign");
    sign = w > 0 ? 1.0 : -1.0;
  }
  const Eigen::Vector3d u = sign * normal;
  const Eigen::Vector3d r1 = P[0] - c;
  Eigen::Vector3d l = u.cross(r1);
  if (l.norm() < 1e-6 * radius)
    throw FrameError("board frame: the first point " + describe(P[0]) +
                     " is at the centroid; it cannot give the frame's in-plane direction");
  l.normalize();
  const Eigen::Vector3d f = l.cross(u);

  out.centroid = c;
  out.normal = u;
  out.T_points_board.linear().col(0) = f;
  out.T_points_board.linear().col(1) = l;
  out.T_points_board.linear().col(2) = u;
  out.T_points_board.translation() = c;
  double sum = 0.0;
  for (const auto& p : P) {
    out.plane_residuals.push_back(u.dot(p - c));
    sum += out.plane_residuals.back() * out.plane_residuals.back();
  }
  out.plane_rms = std::sqrt(sum / static_cast<double>(n));
  return out;
}

}  // namespace mspipe::calibration
