#include "tracking/map.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>
#include <stdexcept>
#include <string>

namespace mspipe::slam {

// --- MapPoint ----------------------------------------------------------------

MapPoint::MapPoint(std::uint64_t id_, const Eigen::Vector3d& position_, const KeyFramePtr& reference_,
                   std::uint64_t first_frame_id_)
    : id(id_),
      first_keyframe_id(reference_ ? reference_->id : kNoId),
      first_frame_id(first_frame_id_),
      position(position_),
      reference(reference_) {}

int MapPoint::index_in(std::uint64_t keyframe_id) const {
  const auto it = observations_.find(keyframe_id);
  return it == observations_.end() ? -1 : it->second.index;
}

void MapPoint::update_descriptor() {
  if (bad_ || observations_.empty()) return;
  std::vector<cv::Mat> descriptors;
  descriptors.reserve(observations_.size());
  for (const auto& [kf_id, obs] : observations_)
    if (!obs.keyframe->bad()) descriptors.push_back(obs.keyframe->features.descriptors.row(obs.index));
  if (descriptors.empty()) return;
  const std::size_t n = descriptors.size();
  // The descriptor with the least median distance to the others.
  std::vector<std::vector<int>> distances(n, std::vector<int>(n, 0));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      distances[i][j] = distances[j][i] = descriptor_distance(descriptors[i], descriptors[j]);
  int best_median = std::numeric_limits<int>::max();
  std::size_t best = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<int> row = distances[i];
    std::nth_element(row.begin(), row.begin() + static_cast<std::ptrdiff_t>((n - 1) / 2), row.end());
    const int median = row[(n - 1) / 2];
    if (median < best_median) {
      best_median = median;
      best = i;
    }
  }
  descriptor = descriptors[best].clone();
}

void MapPoint::update_normal_and_depth(const ScalePyramid& pyramid) {
  if (bad_ || observations_.empty() || !reference) return;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& [kf_id, obs] : observations_) {
    const Eigen::Vector3d ray = position - obs.keyframe->center();
    const double norm = ray.norm();
    if (norm <= 0) continue;
    sum += ray / norm;
    ++n;
  }
  if (n > 0 && sum.norm() > 0) normal = sum.normalized();
  const int ref_index = index_in(reference->id);
  if (ref_index < 0) return;
  const double distance = (position - reference->center()).norm();
  const int level = reference->features.keys_un[static_cast<std::size_t>(ref_index)].octave;
  max_distance = static_cast<float>(distance * pyramid.scale[static_cast<std::size_t>(level)]);
  min_distance = max_distance / pyramid.scale.back();
}

int MapPoint::predict_level(double distance, const ScalePyramid& pyramid) const {
  return pyramid.predict_level(distance, max_distance);
}

// --- KeyFrame ----------------------------------------------------------------

KeyFrame::KeyFrame(std::uint64_t id_, const SlamFrame& frame)
    : id(id_),
      frame_id(frame.id),
      timestamp(frame.timestamp),
      camera(frame.camera),
      pyramid(frame.pyramid),
      features(frame.features),
      points(frame.points) {
  set_pose(frame.T_cw());
}

KeyFrame::KeyFrame(std::uint64_t id_, std::uint64_t frame_id_, double timestamp_,
                   std::shared_ptr<const SlamCamera> camera_, std::shared_ptr<const ScalePyramid> pyramid_,
                   FeatureSet features_, const Eigen::Isometry3d& T_cw)
    : id(id_),
      frame_id(frame_id_),
      timestamp(timestamp_),
      camera(std::move(camera_)),
      pyramid(std::move(pyramid_)),
      features(std::move(features_)) {
  points.assign(features.size(), nullptr);
  set_pose(T_cw);
}

void KeyFrame::set_pose(const Eigen::Isometry3d& T_cw) {
  T_cw_ = T_cw;
  center_ = T_cw.inverse().translation();
}

int KeyFrame::tracked_points(int min_observations) const {
  int n = 0;
  for (const MapPointPtr& p : points) {
    if (!p || p->bad()) continue;
    if (min_observations <= 0 || p->num_observations() >= min_observations) ++n;
  }
  return n;
}

std::vector<MapPointPtr> KeyFrame::live_points() const {
  std::vector<MapPointPtr> out;
  out.reserve(points.size());
  for (const MapPointPtr& p : points)
    if (p && !p->bad()) out.push_back(p);
  std::sort(out.begin(), out.end(), [](const MapPointPtr& a, const MapPointPtr& b) { return a->id < b->id; });
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

double KeyFrame::scene_depth_quantile(double q) const {
  std::vector<double> depths;
  depths.reserve(points.size());
  for (const MapPointPtr& p : points)
    if (p && !p->bad()) depths.push_back((T_cw_ * p->position).z());
  if (depths.empty()) return -1.0;
  std::sort(depths.begin(), depths.end());
  return depths[static_cast<std::size_t>(static_cast<double>(depths.size() - 1) / q)];
}

bool KeyFrame::unproject(int i, Eigen::Vector3d* X_w) const {
  const auto k = static_cast<std::size_t>(i);
  const float z = features.depth[k];
  if (z <= 0) return false;
  const cv::Point2f& p = features.keys_un[k].pt;
  const Eigen::Vector3d X_c((p.x - camera->cx) * z * camera->inv_fx, (p.y - camera->cy) * z * camera->inv_fy, z);
  *X_w = T_cw_.inverse() * X_c;
  return true;
}

void KeyFrame::order_connections() {
  std::vector<std::pair<int, KeyFramePtr>> sorted;
  sorted.reserve(connections_.size());
  for (const auto& [other_id, entry] : connections_) sorted.emplace_back(entry.second, entry.first);
  std::stable_sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) {
    if (a.first != b.first) return a.first > b.first;
    return a.second->id < b.second->id;
  });
  ordered_.clear();
  for (auto& s : sorted) ordered_.push_back(std::move(s.second));
}

void KeyFrame::add_connection(const KeyFramePtr& other, int weight_) {
  auto it = connections_.find(other->id);
  if (it != connections_.end() && it->second.second == weight_) return;
  connections_[other->id] = {other, weight_};
  order_connections();
}

void KeyFrame::erase_connection(std::uint64_t other_id) {
  if (connections_.erase(other_id) > 0) order_connections();
}

int KeyFrame::weight(std::uint64_t other_id) const {
  const auto it = connections_.find(other_id);
  return it == connections_.end() ? 0 : it->second.second;
}

std::vector<KeyFramePtr> KeyFrame::best_covisibles(std::size_t n) const {
  return {ordered_.begin(), ordered_.begin() + static_cast<std::ptrdiff_t>(std::min(n, ordered_.size()))};
}

std::vector<KeyFramePtr> KeyFrame::covisibles_with_weight(int min_weight) const {
  std::vector<KeyFramePtr> out;
  for (const KeyFramePtr& kf : ordered_) {
    if (weight(kf->id) < min_weight) break;
    out.push_back(kf);
  }
  return out;
}

void KeyFrame::set_parent(const KeyFramePtr& parent) {
  parent_ = parent;
  if (parent) parent->add_child(shared_from_this());
}

void KeyFrame::update_connections() {
  constexpr int kMinWeight = 15;
  std::map<std::uint64_t, std::pair<KeyFramePtr, int>> counter;
  for (const MapPointPtr& p : points) {
    if (!p || p->bad()) continue;
    for (const auto& [kf_id, obs] : p->observations()) {
      if (kf_id == id || obs.keyframe->bad()) continue;
      auto& entry = counter[kf_id];
      entry.first = obs.keyframe;
      ++entry.second;
    }
  }
  if (counter.empty()) return;
  const KeyFramePtr self = shared_from_this();
  const std::map<std::uint64_t, std::pair<KeyFramePtr, int>> previous = std::move(connections_);
  connections_.clear();
  int best_weight = 0;
  KeyFramePtr best;
  for (const auto& [other_id, entry] : counter) {
    if (entry.second > best_weight) {
      best_weight = entry.second;
      best = entry.first;
    }
    if (entry.second >= kMinWeight) {
      connections_[other_id] = entry;
      entry.first->add_connection(self, entry.second);
    }
  }
  if (connections_.empty() && best) {
    connections_[best->id] = {best, best_weight};
    best->add_connection(self, best_weight);
  }
  // Neighbours that no longer share enough points lose their edge to this one.
  for (const auto& [other_id, entry] : previous)
    if (connections_.count(other_id) == 0) entry.first->erase_connection(id);
  order_connections();
  if (first_connection_ && !origin && !ordered_.empty()) {
    set_parent(ordered_.front());
    first_connection_ = false;
  }
}

// --- Map -------------------------------------------------------------------

void Map::reserve_ids(std::uint64_t next_keyframe_id, std::uint64_t next_point_id) {
  next_keyframe_id_ = std::max<std::uint64_t>(next_keyframe_id_, next_keyframe_id);
  next_point_id_ = std::max<std::uint64_t>(next_point_id_, next_point_id);
}

void Map::add_keyframe(const KeyFramePtr& keyframe) {
  if (keyframe->map_id == kNoMap) keyframe->map_id = active_map_;
  maps_with_keyframes_.insert(keyframe->map_id);
  keyframes_[keyframe->id] = keyframe;
  max_keyframe_id_ = std::max(max_keyframe_id_, keyframe->id);
}

void Map::add_point(const MapPointPtr& point) {
  point->map_id = point->reference && point->reference->map_id != kNoMap ? point->reference->map_id : active_map_;
  points_[point->id] = point;
}

void Map::add_observation(const MapPointPtr& point, const KeyFramePtr& keyframe, int index) {
  if (point->observations_.count(keyframe->id) > 0) return;
  point->observations_[keyframe->id] = {keyframe, index};
  point->num_obs_ += keyframe->features.has_right(static_cast<std::size_t>(index)) ? 2 : 1;
  keyframe->points[static_cast<std::size_t>(index)] = point;
}

void Map::erase_observation(const MapPointPtr& point, const KeyFrame& keyframe) {
  auto it = point->observations_.find(keyframe.id);
  if (it == point->observations_.end()) return;
  const auto index = static_cast<std::size_t>(it->second.index);
  KeyFramePtr kf = it->second.keyframe;
  point->num_obs_ -= kf->features.has_right(index) ? 2 : 1;
  point->observations_.erase(it);
  if (kf->points[index] == point) kf->points[index] = nullptr;
  if (point->reference && point->reference->id == keyframe.id)
    point->reference = point->observations_.empty() ? nullptr : point->observations_.begin()->second.keyframe;
  if (point->num_obs_ <= 2) erase_point(point);
}

void Map::erase_point(const MapPointPtr& point) {
  if (point->bad_) return;
  point->bad_ = true;
  for (auto& [kf_id, obs] : point->observations_) {
    auto& slot = obs.keyframe->points[static_cast<std::size_t>(obs.index)];
    if (slot == point) slot = nullptr;
  }
  point->observations_.clear();
  point->num_obs_ = 0;
  point->reference.reset();
  points_.erase(point->id);
}

void Map::replace_point(const MapPointPtr& old_point, const MapPointPtr& by) {
  if (old_point == by || old_point->bad_ || by->bad_) return;
  for (auto& [kf_id, obs] : old_point->observations_) {
    const KeyFramePtr& kf = obs.keyframe;
    auto& slot = kf->points[static_cast<std::size_t>(obs.index)];
    if (by->observations_.count(kf_id) == 0) {
      slot = nullptr;
      add_observation(by, kf, obs.index);
    } else if (slot == old_point) {
      slot = nullptr;  // that keyframe already sees `by` through another feature
    }
  }
  by->found += old_point->found;
  by->visible += old_point->visible;
  by->update_descriptor();
  old_point->bad_ = true;
  old_point->observations_.clear();
  old_point->num_obs_ = 0;
  old_point->reference.reset();
  old_point->replaced_by = by;
  points_.erase(old_point->id);
}

bool Map::erase_keyframe(const KeyFramePtr& kf) {
  if (kf->bad_ || kf->origin || kf->not_erase) return false;
  for (const auto& [other_id, entry] : kf->connections_) entry.first->erase_connection(kf->id);
  for (std::size_t i = 0; i < kf->points.size(); ++i)
    if (MapPointPtr p = kf->points[i]) erase_observation(p, *kf);
  kf->connections_.clear();
  kf->ordered_.clear();

  // Re-attach the children: repeatedly give the child with the strongest
  // covisibility to an already-attached keyframe that one as its parent.
  std::set<std::uint64_t> candidates;
  if (kf->parent_) candidates.insert(kf->parent_->id);
  std::map<std::uint64_t, KeyFramePtr> children = kf->children_;
  while (!children.empty()) {
    int best_weight = -1;
    KeyFramePtr best_child, best_parent;
    for (const auto& [child_id, child] : children) {
      if (child->bad_) continue;
      for (const KeyFramePtr& candidate : child->ordered_) {
        if (candidates.count(candidate->id) == 0) continue;
        const int w = child->weight(candidate->id);
        if (w > best_weight) {
          best_weight = w;
          best_child = child;
          best_parent = candidate;
        }
      }
    }
    if (!best_child) break;
    best_child->set_parent(best_parent);
    candidates.insert(best_child->id);
    children.erase(best_child->id);
  }
  for (const auto& [child_id, child] : children) child->set_parent(kf->parent_);
  if (kf->parent_) {
    kf->parent_->erase_child(kf->id);
    kf->T_c_parent = kf->T_cw_ * kf->parent_->T_wc();
  }
  kf->children_.clear();
  kf->loop_edges.clear();
  kf->bad_ = true;
  ++keyframes_erased_;
  keyframes_.erase(kf->id);
  database_.erase(kf->id);
  return true;
}

std::vector<KeyFramePtr> Map::keyframes() const {
  std::vector<KeyFramePtr> out;
  out.reserve(keyframes_.size());
  for (const auto& [id, kf] : keyframes_) out.push_back(kf);
  return out;
}

std::vector<MapPointPtr> Map::points() const {
  std::vector<MapPointPtr> out;
  out.reserve(points_.size());
  for (const auto& [id, p] : points_) out.push_back(p);
  return out;
}

KeyFramePtr Map::keyframe(std::uint64_t id) const {
  const auto it = keyframes_.find(id);
  return it == keyframes_.end() ? nullptr : it->second;
}

void Map::transform(const Sim3& S) {
  transform_where(
      S, [](std::uint32_t) { return true; }, true);
}

void Map::transform(const Sim3& S, std::uint32_t map_id) {
  transform_where(
      S, [map_id](std::uint32_t id) { return id == map_id; }, map_id == active_map_);
}

void Map::transform_where(const Sim3& S, const std::function<bool(std::uint32_t)>& in_map, bool with_motion_field) {
  for (auto& [id, p] : points_) {
    if (!in_map(p->map_id)) continue;
    p->move_with(S);
    p->position_gba = S * p->position_gba;
    p->normal = S.R * p->normal;
    p->min_distance = static_cast<float>(p->min_distance * S.s);
    p->max_distance = static_cast<float>(p->max_distance * S.s);
  }
  if (motion_field_ && with_motion_field) motion_field_ = motion_field_->transformed(S);
  for (auto& [id, kf] : keyframes_) {
    if (!in_map(kf->map_id)) continue;
    Eigen::Isometry3d T_wc = Eigen::Isometry3d::Identity();
    T_wc.linear() = S.R * kf->T_wc().linear();
    T_wc.translation() = S * kf->center();
    kf->set_pose(T_wc.inverse());
  }
  ++change_index_;
}

std::uint32_t Map::start_new_map() {
  // Past every id in use (a loaded map file may hold any).
  while (maps_with_keyframes_.count(next_map_id_) > 0 || next_map_id_ == active_map_) ++next_map_id_;
  active_map_ = next_map_id_++;
  return active_map_;
}

std::vector<std::uint32_t> Map::map_ids() const {
  std::set<std::uint32_t> ids;
  for (const auto& [id, kf] : keyframes_) ids.insert(kf->map_id);
  return {ids.begin(), ids.end()};
}

std::size_t Map::num_keyframes_in(std::uint32_t map_id) const {
  return static_cast<std::size_t>(
      std::count_if(keyframes_.begin(), keyframes_.end(), [&](const auto& e) { return e.second->map_id == map_id; }));
}

std::vector<KeyFramePtr> Map::keyframes_in(std::uint32_t map_id) const {
  std::vector<KeyFramePtr> out;
  for (const auto& [id, kf] : keyframes_)
    if (kf->map_id == map_id) out.push_back(kf);
  return out;
}

std::vector<MapPointPtr> Map::points_in(std::uint32_t map_id) const {
  std::vector<MapPointPtr> out;
  for (const auto& [id, p] : points_)
    if (p->map_id == map_id) out.push_back(p);
  return out;
}

void Map::merge_map(std::uint32_t from, std::uint32_t into, const Sim3& S) {
  if (from == into) return;
  for (auto& [id, kf] : keyframes_)
    if (kf->map_id == from) kf->map_id = into;
  for (auto& [id, p] : points_)
    if (p->map_id == from) p->map_id = into;
  if (active_map_ == from) active_map_ = into;
  merges_.push_back({from, into, S});
  ++change_index_;
}

void Map::erase_map(std::uint32_t map_id) {
  for (auto it = points_.begin(); it != points_.end();) {
    MapPoint& p = *it->second;
    if (p.map_id != map_id) {
      ++it;
      continue;
    }
    break_links(p);
    p.bad_ = true;
    it = points_.erase(it);
  }
  for (auto it = keyframes_.begin(); it != keyframes_.end();) {
    KeyFrame& kf = *it->second;
    if (kf.map_id != map_id) {
      ++it;
      continue;
    }
    break_links(kf);
    database_.erase(kf.id);
    it = keyframes_.erase(it);
  }
  origins.erase(
      std::remove_if(origins.begin(), origins.end(), [&](const KeyFramePtr& o) { return o->map_id == map_id; }),
      origins.end());
  ++change_index_;
}

int MapPoint::label() const {
  std::map<int, int> votes;
  for (const auto& [kf_id, obs] : observations_) {
    const std::vector<std::uint16_t>& labels = obs.keyframe->features.labels;
    const auto i = static_cast<std::size_t>(obs.index);
    if (i < labels.size()) ++votes[labels[i]];
  }
  int best = -1, best_votes = 0;
  for (const auto& [label, n] : votes)
    if (n > best_votes) best = label, best_votes = n;
  return best;
}

void Map::set_motion(MotionFieldPtr field, const std::vector<std::pair<MapPointPtr, Eigen::Vector3d>>& rest_positions,
                     const std::vector<PointMotionPtr>& motions) {
  if (rest_positions.size() != motions.size())
    throw std::invalid_argument("Map::set_motion: " + std::to_string(motions.size()) + " motions for " +
                                std::to_string(rest_positions.size()) + " points");
  motion_field_ = std::move(field);
  for (std::size_t i = 0; i < motions.size(); ++i) {
    const MapPointPtr& p = rest_positions[i].first;
    if (!p || p->bad()) continue;
    p->position = rest_positions[i].second;
    p->motion = motions[i];
  }
  ++change_index_;
}

void Map::break_links(KeyFrame& kf) {
  kf.connections_.clear();
  kf.ordered_.clear();
  kf.parent_.reset();
  kf.children_.clear();
  kf.loop_edges.clear();
  kf.points.clear();
}

void Map::break_links(MapPoint& p) {
  p.observations_.clear();
  p.reference.reset();
  p.replaced_by.reset();
}

void Map::clear() {
  for (auto& [id, kf] : keyframes_) break_links(*kf);
  for (auto& [id, p] : points_) break_links(*p);
  keyframes_.clear();
  points_.clear();
  database_.clear();
  origins.clear();
}

}  // namespace mspipe::slam
