// A known-answer two-view set-up for the geometric filter tests: random 3-D
// points seen by two cameras with a known relative pose; chosen points move
// between the views by a known amount.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "mspipe/slam/feature_filter.hpp"
#include "tests/pinhole_test_camera.hpp"

namespace mspipe::slam::testing {

struct TwoView {
  CameraModel camera;
  Eigen::Isometry3d T_cw_previous = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_cw_current = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> points;          ///< world, where they were in the previous view
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();  ///< true: x_cur^T F x_prev = 0
};

inline CameraModel test_camera() { return pinhole_test_model(); }

/// `n` points 1.5-3 m in front of the previous camera; the current camera
/// moved by `translation` (previous camera frame) and turned by `rotation_deg` about y.
inline TwoView make_two_view(int n, const Eigen::Vector3d& translation, double rotation_deg, std::uint64_t seed) {
  TwoView v;
  v.camera = test_camera();
  Eigen::Isometry3d T_prev_cur = Eigen::Isometry3d::Identity();
  T_prev_cur.linear() = Eigen::AngleAxisd(rotation_deg * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T_prev_cur.translation() = translation;
  v.T_cw_current = T_prev_cur.inverse();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  while (static_cast<int>(v.points.size()) < n) {
    const double z = 1.5 + 1.5 * u(rng);
    const Eigen::Vector3d X = v.camera.unproject(20 + 600 * u(rng), 20 + 440 * u(rng), z);
    const Eigen::Vector3d c = v.T_cw_current * X;
    if (c.z() <= 0) continue;
    const Eigen::Vector2d q = v.camera.project(c);
    if (q.x() < 5 || q.y() < 5 || q.x() > 635 || q.y() > 475) continue;
    v.points.push_back(X);
  }
  const Eigen::Isometry3d T_cur_prev = v.T_cw_current * v.T_cw_previous.inverse();
  const Eigen::Vector3d t = T_cur_prev.translation();
  Eigen::Matrix3d tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  const Eigen::Matrix3d Kinv = v.camera.K().inverse();
  v.F = Kinv.transpose() * tx * T_cur_prev.linear() * Kinv;
  return v;
}

/// The filter input of the current view: one keypoint per point at its
/// current projection plus `shift[i]` (pixels; the point moved), matched to
/// its previous projection (with noise) and to its map point (where it was).
inline FeatureFilterInput two_view_input(const TwoView& v, const std::vector<Eigen::Vector2d>& shift, double noise_px,
                                         std::uint64_t seed) {
  FeatureFilterInput in;
  in.camera = v.camera;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px);
  for (std::size_t i = 0; i < v.points.size(); ++i) {
    const Eigen::Vector2d cur = v.camera.project(v.T_cw_current * v.points[i]) + shift[i];
    in.keypoints.emplace_back(static_cast<float>(cur.x() + noise(rng)), static_cast<float>(cur.y() + noise(rng)), 8.f);
  }
  in.resize_to_keypoints();
  for (std::size_t i = 0; i < v.points.size(); ++i) {
    in.has_previous[i] = true;
    in.previous_pixel[i] = v.camera.project(v.T_cw_previous * v.points[i]);
    in.has_map_point[i] = true;
    in.map_point_world[i] = v.points[i];
    in.map_point_id[i] = i;
  }
  return in;
}

/// The unit normal of the true epipolar line of point i in the current image.
inline Eigen::Vector2d epipolar_normal(const TwoView& v, std::size_t i) {
  const Eigen::Vector3d l = v.F * v.camera.project(v.T_cw_previous * v.points[i]).homogeneous();
  return Eigen::Vector2d(l.x(), l.y()).normalized();
}

}  // namespace mspipe::slam::testing
