#include "place_recognition/loop_closer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "place_recognition/global_bundle_adjustment.hpp"
#include "place_recognition/sim3_matching.hpp"
#include "place_recognition/sim3_refinement.hpp"
#include "tracking/orb_matcher.hpp"

namespace mspipe::slam {

std::string LoopClosingOptions::validate() const {
  std::ostringstream why;
  if (consistency < 1)
    why << "consistency = " << consistency << " must be >= 1";
  else if (min_keyframes < 0)
    why << "min_keyframes = " << min_keyframes << " must be >= 0";
  else if (min_bow_matches < 3)
    why << "min_bow_matches = " << min_bow_matches << " must be >= 3";
  else if (!(bow_nn_ratio > 0 && bow_nn_ratio <= 1))
    why << "bow_nn_ratio = " << bow_nn_ratio << " must be in (0, 1]";
  else if (ransac_iterations < 1)
    why << "ransac_iterations = " << ransac_iterations << " must be >= 1";
  else if (min_sim3_inliers < 3)
    why << "min_sim3_inliers = " << min_sim3_inliers << " must be >= 3";
  else if (!(guided_radius_px > 0))
    why << "guided_radius_px = " << guided_radius_px << " must be > 0";
  else if (!(refine_chi2 > 0))
    why << "refine_chi2 = " << refine_chi2 << " must be > 0";
  else if (min_loop_matches < min_sim3_inliers)
    why << "min_loop_matches = " << min_loop_matches << " must be >= min_sim3_inliers (" << min_sim3_inliers << ")";
  else if (!(projection_radius_px > 0))
    why << "projection_radius_px = " << projection_radius_px << " must be > 0";
  else if (!(fuse_radius_px > 0))
    why << "fuse_radius_px = " << fuse_radius_px << " must be > 0";
  else if (essential_min_weight < 1)
    why << "essential_min_weight = " << essential_min_weight << " must be >= 1";
  else if (pose_graph_iterations < 1)
    why << "pose_graph_iterations = " << pose_graph_iterations << " must be >= 1";
  else if (global_ba_iterations < 1)
    why << "global_ba_iterations = " << global_ba_iterations << " must be >= 1";
  else if (const std::string e = place.validate(); !e.empty())
    why << "place: " << e;
  return why.str();
}

struct LoopCloser::Match {
  KeyFramePtr loop;                      ///< the matched keyframe
  Sim3 S_cw;                             ///< the corrected pose of the current keyframe
  std::vector<MapPointPtr> matched;      ///< per current-keyframe feature: its loop-side point
  std::vector<MapPointPtr> loop_points;  ///< the points of the loop keyframe and its covisibles
  int sim3_inliers = 0;
  int matches = 0;
};

namespace {

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

Sim3 sim3_of(const KeyFrame& kf) { return Sim3::from_isometry(kf.T_cw()); }

double level_sigma2(const KeyFrame& kf, std::size_t i) {
  return kf.pyramid->sigma2[static_cast<std::size_t>(kf.features.keys_un[i].octave)];
}

Eigen::Vector2d pixel(const KeyFrame& kf, std::size_t i) {
  const cv::Point2f& p = kf.features.keys_un[i].pt;
  return {p.x, p.y};
}

}  // namespace

LoopCloser::LoopCloser(const BowVocabulary& vocabulary, const LoopClosingOptions& options)
    : vocabulary_(vocabulary), options_(options) {
  if (const std::string e = options_.validate(); !e.empty()) throw std::invalid_argument("LoopClosingOptions: " + e);
  if (vocabulary_.empty()) throw std::invalid_argument("LoopCloser: the vocabulary is empty");
  if (options_.threaded) worker_ = std::thread([this] { run(); });
}

LoopCloser::~LoopCloser() {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    stop_ = true;
    queue_.clear();
  }
  queue_cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void LoopCloser::on_keyframe(const KeyFramePtr& keyframe, Map& map) {
  if (!options_.threaded) {
    process(keyframe, map);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    if (stop_) return;
    queue_.emplace_back(keyframe, &map);
  }
  queue_cv_.notify_all();
}

void LoopCloser::finish() {
  if (!worker_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    stop_ = true;  // the worker drains the queue first
  }
  queue_cv_.notify_all();
  worker_.join();
}

void LoopCloser::reset() {
  std::unique_lock<std::mutex> lock(queue_mutex_);
  queue_.clear();
  queue_cv_.wait(lock, [this] { return !busy_; });
  // The worker touches this state only while busy.
  groups_.clear();
  has_loop_ = false;
}

LoopClosingStats LoopCloser::stats() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  return stats_;
}

void LoopCloser::log(const std::string& line) const {
  if (log_) log_(line);
}

void LoopCloser::run() {
  for (;;) {
    std::pair<KeyFramePtr, Map*> item;
    {
      std::unique_lock<std::mutex> lock(queue_mutex_);
      queue_cv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stop requested and drained
      item = queue_.front();
      queue_.pop_front();
      busy_ = true;
    }
    process(item.first, *item.second);
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      busy_ = false;
    }
    queue_cv_.notify_all();
  }
}

void LoopCloser::process(const KeyFramePtr& kf, Map& map) {
  const auto t0 = std::chrono::steady_clock::now();
  LoopClosure closure;
  {
    std::lock_guard<std::mutex> lock(map.mutex());
    // Culled, or dropped by a map reset, since it was queued.
    if (kf->bad() || map.keyframe(kf->id) != kf || !kf->features.has_bow) return;
    {
      std::lock_guard<std::mutex> stats_lock(stats_mutex_);
      ++stats_.keyframes;
    }
    const std::vector<KeyFramePtr> candidates = detect(kf, map);
    if (candidates.empty()) return;
    Match match;
    if (!compute_sim3(kf, candidates, &match)) return;
    closure = correct(kf, match, map);
    closure.correction_ms = elapsed_ms(t0);
  }
  const std::string what = closure.merged ? "maps merged (" + std::to_string(closure.merged_from_map) + " into " +
                                                std::to_string(closure.map_id) + ")"
                                          : "loop closed";
  char line[360];
  std::snprintf(line, sizeof line,
                "%s: keyframe %llu (t %.3f s) with keyframe %llu, %d Sim(3) inliers, %d matches, %d fused; "
                "keyframe moved %.4f m, %.3f deg, scale %.4f; %d keyframes, %d essential edges, %.1f ms",
                what.c_str(), static_cast<unsigned long long>(closure.keyframe_id), closure.timestamp,
                static_cast<unsigned long long>(closure.loop_keyframe_id), closure.sim3_inliers, closure.matches,
                closure.fused, closure.translation_m, closure.rotation_deg, closure.scale, closure.keyframes,
                closure.essential_edges, closure.correction_ms);
  log(line);
  if (options_.global_ba) global_bundle_adjustment(map, closure);
  std::lock_guard<std::mutex> lock(stats_mutex_);
  stats_.loops.push_back(closure);
}

std::vector<KeyFramePtr> LoopCloser::detect(const KeyFramePtr& kf, const Map& map) {
  const auto min_keyframes = static_cast<std::uint64_t>(options_.min_keyframes);
  if (map.num_keyframes() < min_keyframes || (has_loop_ && kf->id < last_loop_keyframe_ + min_keyframes)) return {};

  const double min_score = lowest_covisible_score(*kf);
  const std::vector<KeyFramePtr> candidates = loop_candidates(*kf, min_score, map, options_.place);
  if (candidates.empty()) {
    groups_.clear();
    return {};
  }

  // Covisibility consistency: a candidate's group must overlap a group that
  // was consistent for the previous keyframe; the consistency count grows by
  // one along such a chain.
  std::vector<Group> current;
  std::vector<bool> group_extended(groups_.size(), false);
  std::vector<KeyFramePtr> enough;
  for (const KeyFramePtr& c : candidates) {
    Group g;
    g.ids.insert(c->id);
    for (const auto& [id, entry] : c->connections()) g.ids.insert(id);
    bool consistent = false, accepted = false;
    for (std::size_t i = 0; i < groups_.size(); ++i) {
      const bool overlap =
          std::any_of(g.ids.begin(), g.ids.end(), [&](std::uint64_t id) { return groups_[i].ids.count(id) > 0; });
      if (!overlap) continue;
      consistent = true;
      const int count = groups_[i].consistency + 1;
      if (!group_extended[i]) {
        current.push_back({g.ids, count});
        group_extended[i] = true;
      }
      if (count >= options_.consistency && !accepted) {
        enough.push_back(c);
        accepted = true;
      }
    }
    if (!consistent) {
      g.consistency = 0;
      current.push_back(std::move(g));
      if (options_.consistency <= 1) enough.push_back(c);
    }
  }
  groups_ = std::move(current);
  if (!enough.empty()) {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    stats_.consistent_candidates += enough.size();
  }
  return enough;
}

bool LoopCloser::compute_sim3(const KeyFramePtr& kf, const std::vector<KeyFramePtr>& candidates, Match* match) {
  const OrbMatcher matcher(options_.bow_nn_ratio, true);
  const Eigen::Matrix3d K = kf->camera->K();
  for (const KeyFramePtr& cand : candidates) {
    if (cand->bad()) continue;
    std::vector<MapPointPtr> bow_matches;
    if (matcher.search_by_bow(*kf, *cand, bow_matches) < options_.min_bow_matches) continue;

    // RANSAC over the matched pairs, each point in its own camera's frame.
    std::vector<Eigen::Vector3d> P1, P2;
    std::vector<Eigen::Vector2d> px1, px2;
    std::vector<double> s1, s2;
    std::vector<std::size_t> feature;
    for (std::size_t i = 0; i < bow_matches.size(); ++i) {
      const MapPointPtr& p1 = kf->points[i];
      const MapPointPtr& p2 = bow_matches[i];
      if (!p1 || !p2 || p1->bad() || p2->bad()) continue;
      const int i2 = p2->index_in(cand->id);
      if (i2 < 0) continue;
      P1.push_back(kf->T_cw() * p1->position);
      P2.push_back(cand->T_cw() * p2->position);
      px1.push_back(pixel(*kf, i));
      px2.push_back(pixel(*cand, static_cast<std::size_t>(i2)));
      s1.push_back(level_sigma2(*kf, i));
      s2.push_back(level_sigma2(*cand, static_cast<std::size_t>(i2)));
      feature.push_back(i);
    }
    if (static_cast<int>(P1.size()) < options_.min_bow_matches) continue;
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      ++stats_.sim3_attempts;
    }
    Sim3RansacOptions ransac;
    ransac.iterations = options_.ransac_iterations;
    ransac.min_inliers = options_.min_sim3_inliers;
    ransac.fix_scale = options_.fix_scale;
    ransac.seed = options_.seed ^ (kf->id * 0x9E3779B97F4A7C15ull) ^ (cand->id * 0xC2B2AE3D27D4EB4Full);
    const Sim3Result r = estimate_sim3_ransac(P1, P2, px1, px2, s1, s2, K, ransac);
    if (!r.success) continue;

    // The RANSAC inliers, then more matches where the similarity puts the points.
    std::vector<MapPointPtr> matched(kf->points.size(), nullptr);
    for (std::size_t k = 0; k < feature.size(); ++k)
      if (r.inliers[k]) matched[feature[k]] = bow_matches[feature[k]];
    search_by_sim3(*kf, *cand, matched, r.S_1_2, options_.guided_radius_px);

    std::vector<Sim3Match> pairs;
    std::vector<std::size_t> pair_feature;
    for (std::size_t i = 0; i < matched.size(); ++i) {
      const MapPointPtr& p1 = kf->points[i];
      const MapPointPtr& p2 = matched[i];
      if (!p1 || !p2 || p1->bad() || p2->bad()) continue;
      const int i2 = p2->index_in(cand->id);
      if (i2 < 0) continue;
      Sim3Match m;
      m.X1 = kf->T_cw() * p1->position;
      m.X2 = cand->T_cw() * p2->position;
      m.pixel1 = pixel(*kf, i);
      m.pixel2 = pixel(*cand, static_cast<std::size_t>(i2));
      m.inv_sigma2_1 = 1.0 / level_sigma2(*kf, i);
      m.inv_sigma2_2 = 1.0 / level_sigma2(*cand, static_cast<std::size_t>(i2));
      pairs.push_back(m);
      pair_feature.push_back(i);
    }
    Sim3RefinementOptions refine;
    refine.chi2 = options_.refine_chi2;
    refine.fix_scale = options_.fix_scale;
    const Sim3RefinementResult refined = refine_sim3(r.S_1_2, pairs, K, refine);
    if (!refined.success || refined.num_inliers < options_.min_sim3_inliers) continue;
    std::vector<MapPointPtr> inlier_matches(kf->points.size(), nullptr);
    for (std::size_t k = 0; k < pairs.size(); ++k)
      if (refined.inliers[k]) inlier_matches[pair_feature[k]] = matched[pair_feature[k]];

    // The loop side (the candidate and its covisibles) projected with the
    // corrected pose for more matches.
    const Sim3 S_cw = refined.S_1_2 * sim3_of(*cand);
    std::vector<KeyFramePtr> loop_keyframes = cand->covisibles();
    loop_keyframes.push_back(cand);
    std::vector<MapPointPtr> loop_points;
    for (const KeyFramePtr& lk : loop_keyframes) {
      if (lk->bad()) continue;
      for (const MapPointPtr& p : lk->live_points()) {
        if (p->loop_point_for_keyframe == kf->id) continue;
        p->loop_point_for_keyframe = kf->id;
        loop_points.push_back(p);
      }
    }
    std::sort(loop_points.begin(), loop_points.end(),
              [](const MapPointPtr& a, const MapPointPtr& b) { return a->id < b->id; });
    search_by_projection_sim3(*kf, S_cw, loop_points, inlier_matches, options_.projection_radius_px);
    const int total = static_cast<int>(
        std::count_if(inlier_matches.begin(), inlier_matches.end(), [](const MapPointPtr& p) { return p != nullptr; }));
    if (total < options_.min_loop_matches) {
      // Marks must not leak into the next candidate's loop side.
      for (const MapPointPtr& p : loop_points) p->loop_point_for_keyframe = kNoId;
      continue;
    }
    match->loop = cand;
    match->S_cw = S_cw;
    match->matched = std::move(inlier_matches);
    match->loop_points = std::move(loop_points);
    match->sim3_inliers = refined.num_inliers;
    match->matches = total;
    return true;
  }
  return false;
}

LoopClosure LoopCloser::correct(const KeyFramePtr& kf, const Match& match, Map& map) {
  LoopClosure closure;
  closure.keyframe_id = kf->id;
  closure.loop_keyframe_id = match.loop->id;
  closure.timestamp = kf->timestamp;
  closure.sim3_inliers = match.sim3_inliers;
  closure.matches = match.matches;
  closure.scale = match.S_cw.s;
  const Eigen::Isometry3d T_cw_before = kf->T_cw();

  // 1. The keyframe's neighbourhood moves with it: each neighbour keeps its
  //    pose relative to the keyframe, each point its position relative to the
  //    first neighbour that observes it.
  //    A place of another map of the Atlas merges the two: the keyframe's
  //    whole map moves by the similarity into the other's world.
  kf->update_connections();
  const bool merge = match.loop->map_id != kf->map_id;
  closure.merged = merge;
  closure.merged_from_map = kf->map_id;
  closure.map_id = match.loop->map_id;
  std::vector<KeyFramePtr> connected;
  for (const KeyFramePtr& n : merge ? map.keyframes_in(kf->map_id) : kf->covisibles())
    if (!n->bad() && n != kf) connected.push_back(n);
  connected.push_back(kf);
  std::set<std::uint64_t> connected_ids;
  for (const KeyFramePtr& k : connected) connected_ids.insert(k->id);
  std::map<std::uint64_t, Sim3> corrected, uncorrected;
  const Eigen::Isometry3d T_wc = kf->T_wc();
  for (const KeyFramePtr& k : connected) {
    uncorrected[k->id] = sim3_of(*k);
    corrected[k->id] = k == kf ? match.S_cw : Sim3::from_isometry(k->T_cw() * T_wc) * match.S_cw;
  }
  for (const KeyFramePtr& k : connected) {
    const Sim3 S_wi_corrected = corrected[k->id].inverse();
    const Sim3& S_iw = uncorrected[k->id];
    for (const MapPointPtr& p : k->live_points()) {
      if (p->corrected_by_keyframe == kf->id) continue;
      p->move_with(S_wi_corrected * S_iw);
      p->corrected_by_keyframe = kf->id;
      p->corrected_reference = k->id;
      p->update_normal_and_depth(*k->pyramid);
    }
    k->set_pose(corrected[k->id].to_isometry());
  }
  if (merge) map.merge_map(kf->map_id, match.loop->map_id, match.S_cw.inverse() * Sim3::from_isometry(T_cw_before));
  for (const KeyFramePtr& k : connected) k->update_connections();

  // 2. Fusion: the keyframe's matches take the loop side's points, then the
  //    loop side's points are fused into the whole corrected neighbourhood.
  int fused = 0;
  for (std::size_t i = 0; i < match.matched.size(); ++i) {
    const MapPointPtr& loop_point = match.matched[i];
    if (!loop_point || loop_point->bad()) continue;
    const MapPointPtr current = kf->points[i];
    if (current == loop_point) continue;
    if (current && !current->bad()) {
      map.replace_point(current, loop_point);
    } else if (!loop_point->observed_by(kf->id)) {
      map.add_observation(loop_point, kf, static_cast<int>(i));
    } else {
      continue;
    }
    loop_point->update_descriptor();
    loop_point->update_normal_and_depth(*kf->pyramid);
    ++fused;
  }
  for (const KeyFramePtr& k : connected)
    fused += fuse_into_keyframe(k, match.loop_points, map, options_.fuse_radius_px);
  closure.fused = fused;

  // 3. New covisibility across the loop: neighbours each corrected keyframe
  //    gained from the fusion, outside the corrected group.
  std::map<std::uint64_t, std::set<std::uint64_t>> links;
  for (const KeyFramePtr& k : connected) {
    std::set<std::uint64_t> before;
    for (const KeyFramePtr& n : k->covisibles()) before.insert(n->id);
    k->update_connections();
    for (const KeyFramePtr& n : k->covisibles())
      if (before.count(n->id) == 0 && connected_ids.count(n->id) == 0) links[k->id].insert(n->id);
  }
  // The loop itself is an edge even when its covisibility is weak.
  links[kf->id].insert(match.loop->id);

  // 4. The essential graph of the loop's map, vertices at the corrected poses.
  const std::vector<KeyFramePtr> keyframes = map.keyframes_in(match.loop->map_id);
  PoseGraph graph;
  std::map<std::uint64_t, int> vertex;
  std::map<std::uint64_t, Sim3> initial;
  for (const KeyFramePtr& k : keyframes) {
    const auto c = corrected.find(k->id);
    initial[k->id] = c != corrected.end() ? c->second : sim3_of(*k);
    vertex[k->id] = graph.add_vertex(initial[k->id], k == match.loop);
  }
  // Edges other than the new links measure the map before the correction.
  const auto before = [&](const KeyFrame& k) {
    const auto u = uncorrected.find(k.id);
    return u != uncorrected.end() ? u->second : sim3_of(k);
  };
  std::set<std::pair<std::uint64_t, std::uint64_t>> inserted;
  int edges = 0;
  const auto add_edge = [&](std::uint64_t i, std::uint64_t j, const Sim3& S_i_j) {
    const auto key = std::minmax(i, j);
    if (!inserted.insert({key.first, key.second}).second) return;
    graph.add_edge(vertex.at(i), vertex.at(j), S_i_j);
    ++edges;
  };
  const auto known = [&](const KeyFramePtr& k) { return k && !k->bad() && vertex.count(k->id) > 0; };
  for (const auto& [i, neighbours] : links) {
    const KeyFramePtr ki = map.keyframe(i);
    if (!known(ki)) continue;
    for (const std::uint64_t j : neighbours) {
      const KeyFramePtr kj = map.keyframe(j);
      if (!known(kj)) continue;
      const bool the_loop = i == kf->id && j == match.loop->id;
      if (!the_loop && ki->weight(j) < options_.essential_min_weight) continue;
      add_edge(i, j, initial[i] * initial[j].inverse());
    }
  }
  for (const KeyFramePtr& k : keyframes) {
    const Sim3 S_kw = before(*k);
    if (known(k->parent())) add_edge(k->id, k->parent()->id, S_kw * before(*k->parent()).inverse());
    for (const auto& [l_id, l] : k->loop_edges)
      if (known(l) && l_id < k->id) add_edge(k->id, l_id, S_kw * before(*l).inverse());
    for (const KeyFramePtr& n : k->covisibles_with_weight(options_.essential_min_weight)) {
      if (!known(n) || n->id >= k->id || n == k->parent() || k->children().count(n->id) > 0) continue;
      add_edge(k->id, n->id, S_kw * before(*n).inverse());
    }
  }
  PoseGraphOptions pg;
  pg.max_iterations = options_.pose_graph_iterations;
  pg.sim3 = !options_.fix_scale;
  graph.optimize(pg);
  closure.keyframes = static_cast<int>(keyframes.size());
  closure.essential_edges = edges;

  // 5. Poses from the graph; every point follows the keyframe it was
  //    corrected with, or its reference keyframe.
  std::map<std::uint64_t, Sim3> optimised;
  for (const KeyFramePtr& k : keyframes) optimised[k->id] = graph.vertex(vertex[k->id]);
  const std::vector<MapPointPtr> map_points = map.points_in(match.loop->map_id);
  for (const MapPointPtr& p : map_points) {
    if (p->bad()) continue;
    const std::uint64_t ref =
        p->corrected_by_keyframe == kf->id ? p->corrected_reference : (p->reference ? p->reference->id : kNoId);
    const auto o = optimised.find(ref);
    if (o == optimised.end()) continue;
    p->move_with(o->second.inverse() * initial[ref]);
  }
  for (const KeyFramePtr& k : keyframes) k->set_pose(optimised[k->id].to_isometry());
  for (const MapPointPtr& p : map_points)
    if (!p->bad() && p->reference) p->update_normal_and_depth(*p->reference->pyramid);

  // 6. The loop edge, and both ends kept for good.
  kf->loop_edges[match.loop->id] = match.loop;
  match.loop->loop_edges[kf->id] = kf;
  kf->not_erase = true;
  match.loop->not_erase = true;
  for (const MapPointPtr& p : match.loop_points) p->loop_point_for_keyframe = kNoId;
  map.notify_big_change();
  last_loop_keyframe_ = kf->id;
  has_loop_ = true;

  closure.translation_m = (kf->center() - T_cw_before.inverse().translation()).norm();
  closure.rotation_deg =
      Eigen::AngleAxisd(T_cw_before.linear().transpose() * kf->T_cw().linear()).angle() * 180.0 / M_PI;
  return closure;
}

void LoopCloser::global_bundle_adjustment(Map& map, LoopClosure& closure) {
  const GlobalBundleAdjustmentResult r = mspipe::slam::global_bundle_adjustment(map, options_.global_ba_iterations);
  if (r.outcome == GlobalBundleAdjustmentResult::Outcome::kTooSmall) return;
  {
    std::lock_guard<std::mutex> stats_lock(stats_mutex_);
    ++stats_.global_ba_runs;
    if (!r.applied()) ++stats_.global_ba_dropped;
  }
  if (!r.applied()) {
    log(r.outcome == GlobalBundleAdjustmentResult::Outcome::kMapChanged ? "global BA dropped: " + r.message
                                                                        : "global BA failed: " + r.message);
    return;
  }
  closure.global_ba_applied = true;
  closure.global_ba_ms = r.ms;
  closure.global_ba_keyframes = r.keyframes;
  closure.global_ba_points = r.points;
  char line[200];
  std::snprintf(line, sizeof line, "global BA after the loop at keyframe %llu: %d keyframes, %d points, %.1f ms",
                static_cast<unsigned long long>(closure.keyframe_id), r.keyframes, r.points, r.ms);
  log(line);
}

}  // namespace mspipe::slam
