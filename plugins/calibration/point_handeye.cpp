#include "point_handeye.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace mspipe::calibration {
namespace {

void check_pair(const ReferencePoints& touched, const ReferencePoints& seen) {
  if (touched.on_board.size() != seen.on_board.size())
    throw FrameError("point hand-eye: " + std::to_string(touched.on_board.size()) + " touched points but " +
                     std::to_string(seen.on_board.size()) +
                     " seen points; they must be the same points in the same "
                     "order");
}

void finish(PointHandEye& r, const ReferencePoints& touched, const ReferencePoints& seen,
            const std::optional<Eigen::Isometry3d>& T_base_hand) {
  r.residuals = point_residuals(r.T_base_camera, seen.on_board, touched.on_board);
  double sum = 0.0;
  r.max = 0.0;
  for (double e : r.residuals) {
    sum += e * e;
    r.max = std::max(r.max, e);
  }
  r.rms = std::sqrt(sum / static_cast<double>(r.residuals.size()));
  if (T_base_hand) r.T_hand_camera = T_base_hand->inverse() * r.T_base_camera;
}

}  // namespace

Eigen::Isometry3d fit_rigid(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst) {
  if (src.size() != dst.size())
    throw FrameError("rigid fit: " + std::to_string(src.size()) + " source points but " + std::to_string(dst.size()) +
                     " destination points");
  check_spanning_points(src, "rigid fit (source points)");
  check_spanning_points(dst, "rigid fit (destination points)");
  Eigen::Matrix3Xd S(3, src.size()), D(3, dst.size());
  for (std::size_t i = 0; i < src.size(); ++i) {
    S.col(static_cast<Eigen::Index>(i)) = src[i];
    D.col(static_cast<Eigen::Index>(i)) = dst[i];
  }
  Eigen::Isometry3d T;
  T.matrix() = Eigen::umeyama(S, D, false);
  return T;
}

std::vector<double> point_residuals(const Eigen::Isometry3d& T_dst_src, const std::vector<Eigen::Vector3d>& src,
                                    const std::vector<Eigen::Vector3d>& dst) {
  std::vector<double> r;
  r.reserve(src.size());
  for (std::size_t i = 0; i < src.size() && i < dst.size(); ++i) r.push_back((T_dst_src * src[i] - dst[i]).norm());
  return r;
}

PointHandEye point_handeye(const ReferencePoints& touched, const ReferencePoints& seen,
                           const std::optional<Eigen::Isometry3d>& T_base_hand, const BoardFrameOptions& options) {
  check_pair(touched, seen);
  PointHandEye r;
  r.T_base_world = board_frame(touched, options).T_points_board;
  r.T_camera_world = board_frame(seen, options).T_points_board;
  r.T_base_camera = r.T_base_world * r.T_camera_world.inverse();
  finish(r, touched, seen, T_base_hand);
  return r;
}

PointHandEye point_handeye_umeyama(const ReferencePoints& touched, const ReferencePoints& seen,
                                   const std::optional<Eigen::Isometry3d>& T_base_hand,
                                   const BoardFrameOptions& options) {
  check_pair(touched, seen);
  PointHandEye r;
  r.T_base_world = board_frame(touched, options).T_points_board;
  board_frame(seen, options);  // the same checks on the seen set (and its point above)
  r.T_base_camera = fit_rigid(seen.on_board, touched.on_board);
  r.T_camera_world = r.T_base_camera.inverse() * r.T_base_world;
  finish(r, touched, seen, T_base_hand);
  return r;
}

}  // namespace mspipe::calibration
