#include "tracking/frame_pose.hpp"

#include <algorithm>

#include "geometry/bundle_adjustment.hpp"

namespace mspipe::slam {

int optimize_frame_pose(SlamFrame& frame) {
  std::vector<Eigen::Vector3d> points_w;
  std::vector<Observation> observations;
  std::vector<std::size_t> index;
  const ScalePyramid& pyr = *frame.pyramid;
  for (std::size_t i = 0; i < frame.points.size(); ++i) {
    frame.outliers[i] = false;
    const MapPointPtr& p = frame.points[i];
    if (!p || p->bad()) continue;
    const cv::KeyPoint& kp = frame.features.keys_un[i];
    Observation o;
    o.pixel = Eigen::Vector2d(kp.pt.x, kp.pt.y);
    o.right_u = frame.features.observation_right_u(i);
    o.inv_sigma2 = pyr.inv_sigma2[static_cast<std::size_t>(kp.octave)];
    o.point = static_cast<int>(points_w.size());
    points_w.push_back(p->position_at(frame.timestamp));
    observations.push_back(o);
    index.push_back(i);
  }
  if (observations.size() < 3) return 0;
  const PoseOptimizationResult r = optimize_pose(frame.T_cw(), points_w, observations, frame.camera->intrinsics());
  frame.set_pose(r.T_camera_world);
  for (std::size_t k = 0; k < index.size(); ++k) frame.outliers[index[k]] = !r.inliers[k];
  return r.num_inliers;
}

void drop_pose_outliers(SlamFrame& frame) {
  for (std::size_t i = 0; i < frame.points.size(); ++i) {
    if (frame.outliers[i]) frame.points[i] = nullptr;
    frame.outliers[i] = false;
  }
}

PnpPoseResult pose_from_matches_by_pnp(SlamFrame& frame, const std::vector<MapPointPtr>& matches,
                                       int min_correspondences, const PnpOptions& options) {
  PnpPoseResult result;
  std::vector<Eigen::Vector3d> points_w;
  std::vector<Eigen::Vector2d> pixels;
  std::vector<double> sigma2;
  std::vector<std::size_t> feature;
  for (std::size_t i = 0; i < matches.size() && i < frame.size(); ++i) {
    const MapPointPtr& p = matches[i];
    if (!p || p->bad()) continue;
    const cv::KeyPoint& kp = frame.features.keys_un[i];
    points_w.push_back(p->position_at(frame.timestamp));
    pixels.emplace_back(kp.pt.x, kp.pt.y);
    sigma2.push_back(frame.pyramid->sigma2[static_cast<std::size_t>(kp.octave)]);
    feature.push_back(i);
  }
  result.correspondences = static_cast<int>(points_w.size());
  if (result.correspondences < min_correspondences) return result;
  const PnpResult r = solve_pnp_ransac(points_w, pixels, frame.camera->K(), sigma2, options);
  if (!r.success) return result;
  result.pnp_success = true;
  std::fill(frame.points.begin(), frame.points.end(), nullptr);
  for (std::size_t k = 0; k < feature.size(); ++k)
    if (r.inliers[k]) frame.points[feature[k]] = matches[feature[k]];
  frame.set_pose(r.T_camera_world);
  result.inliers = optimize_frame_pose(frame);
  drop_pose_outliers(frame);
  return result;
}

}  // namespace mspipe::slam
