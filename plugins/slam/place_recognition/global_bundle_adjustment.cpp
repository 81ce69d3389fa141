#include "place_recognition/global_bundle_adjustment.hpp"

#include <chrono>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <vector>

#include "geometry/bundle_adjustment.hpp"

namespace mspipe::slam {

GlobalBundleAdjustmentResult global_bundle_adjustment(Map& map, int max_iterations) {
  if (max_iterations < 1)
    throw std::invalid_argument("global_bundle_adjustment: max_iterations = " + std::to_string(max_iterations) +
                                " must be >= 1");
  const auto t0 = std::chrono::steady_clock::now();
  GlobalBundleAdjustmentResult result;
  std::vector<KeyFramePtr> cameras;
  std::vector<MapPointPtr> points;
  std::map<std::uint64_t, int> camera_index;
  std::uint64_t change_index = 0;
  std::unique_ptr<BundleAdjustment> ba;
  {
    std::lock_guard<std::mutex> lock(map.mutex());
    cameras = map.keyframes();
    if (cameras.size() < 2) return result;
    ba = std::make_unique<BundleAdjustment>(cameras.front()->camera->intrinsics());
    for (const KeyFramePtr& k : cameras) camera_index[k->id] = ba->add_camera(k->T_cw(), k->origin);
    for (const MapPointPtr& p : map.points()) {
      if (p->bad()) continue;
      const int pi = ba->add_point(p->position);
      points.push_back(p);
      for (const auto& [kf_id, obs] : p->observations()) {
        const auto c = camera_index.find(kf_id);
        if (c == camera_index.end() || obs.keyframe->bad()) continue;
        const KeyFrame& k = *obs.keyframe;
        const auto f = static_cast<std::size_t>(obs.index);
        const cv::KeyPoint& kp = k.features.keys_un[f];
        Observation o;
        o.camera = c->second;
        o.point = pi;
        o.pixel = Eigen::Vector2d(kp.pt.x, kp.pt.y);
        o.right_u = k.features.observation_right_u(f);
        o.inv_sigma2 = k.pyramid->inv_sigma2[static_cast<std::size_t>(kp.octave)];
        if (p->motion) o.point_offset = p->motion->offset(k.timestamp);
        ba->add_observation(o);
      }
    }
    change_index = map.change_index();
  }
  BundleAdjustmentOptions options;
  options.max_iterations = max_iterations;
  options.remove_outliers_and_refine = false;
  const BundleAdjustmentReport report = ba->solve(options);

  std::lock_guard<std::mutex> lock(map.mutex());
  result.keyframes = static_cast<int>(cameras.size());
  result.points = static_cast<int>(points.size());
  if (!report.usable) {
    result.outcome = GlobalBundleAdjustmentResult::Outcome::kFailed;
    result.message = report.summary;
    return result;
  }
  if (map.change_index() != change_index) {
    result.outcome = GlobalBundleAdjustmentResult::Outcome::kMapChanged;
    result.message = "the map changed frame while it ran";
    return result;
  }
  // New poses for the adjusted keyframes, and for those created meanwhile
  // through their spanning-tree parents (relative pose kept).
  std::map<std::uint64_t, Eigen::Isometry3d> new_pose;
  std::vector<KeyFramePtr> frontier;
  for (const KeyFramePtr& k : cameras) {
    if (k->bad()) continue;
    new_pose[k->id] = ba->camera(camera_index[k->id]);
    frontier.push_back(k);
  }
  while (!frontier.empty()) {
    const KeyFramePtr parent = frontier.back();
    frontier.pop_back();
    for (const auto& [child_id, child] : parent->children()) {
      if (child->bad() || new_pose.count(child_id) > 0) continue;
      new_pose[child_id] = child->T_cw() * parent->T_wc() * new_pose[parent->id];
      frontier.push_back(child);
    }
  }
  // Points: adjusted ones take their new rest position; newer ones follow their
  // reference keyframe (computed with the old poses, before they change).
  std::set<std::uint64_t> adjusted;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (points[i]->bad()) continue;
    points[i]->position = ba->point(static_cast<int>(i));
    adjusted.insert(points[i]->id);
  }
  for (const MapPointPtr& p : map.points()) {
    if (p->bad() || adjusted.count(p->id) > 0 || !p->reference) continue;
    const auto n = new_pose.find(p->reference->id);
    if (n == new_pose.end()) continue;
    p->move_with(Sim3::from_isometry(n->second.inverse() * p->reference->T_cw()));
  }
  for (const KeyFramePtr& k : map.keyframes()) {
    const auto n = new_pose.find(k->id);
    if (n != new_pose.end()) k->set_pose(n->second);
  }
  for (const MapPointPtr& p : map.points())
    if (!p->bad() && p->reference) p->update_normal_and_depth(*p->reference->pyramid);
  map.notify_big_change();
  result.outcome = GlobalBundleAdjustmentResult::Outcome::kApplied;
  result.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace mspipe::slam
