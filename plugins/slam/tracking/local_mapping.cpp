#include "tracking/local_mapping.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <sstream>

#include "geometry/bundle_adjustment.hpp"
#include "geometry/triangulation.hpp"
#include "tracking/orb_matcher.hpp"

namespace mspipe::slam {

std::string LocalMappingOptions::validate() const {
  std::ostringstream why;
  if (ba_iterations < 1)
    why << "ba_iterations = " << ba_iterations << " must be >= 1";
  else if (!(keyframe_redundancy > 0 && keyframe_redundancy <= 1))
    why << "keyframe_redundancy = " << keyframe_redundancy << " must be in (0, 1]";
  else if (triangulation_neighbours < 0)
    why << "triangulation_neighbours = " << triangulation_neighbours << " must be >= 0";
  return why.str();
}

LocalMapper::LocalMapper(Map& map, const BowVocabulary& vocabulary, const LocalMappingOptions& options)
    : map_(map), vocabulary_(vocabulary), options_(options) {
  if (options_.threaded) worker_ = std::thread([this] { run(); });
}

LocalMapper::~LocalMapper() {
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    stop_ = true;
    queue_.clear();
  }
  queue_cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void LocalMapper::insert_keyframe(const KeyFramePtr& keyframe) {
  if (!options_.threaded) {
    process(keyframe);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    queue_.push_back(keyframe);
  }
  queue_cv_.notify_all();
}

bool LocalMapper::accepts_keyframes() const {
  std::lock_guard<std::mutex> lock(queue_mutex_);
  return !busy_ && queue_.empty();
}

std::size_t LocalMapper::queue_size() const {
  std::lock_guard<std::mutex> lock(queue_mutex_);
  return queue_.size();
}

bool LocalMapper::has_queued() const { return queue_size() > 0; }

void LocalMapper::finish() {
  if (!worker_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    stop_ = true;  // the worker drains the queue first
  }
  queue_cv_.notify_all();
  worker_.join();
}

void LocalMapper::reset() {
  {
    std::unique_lock<std::mutex> lock(queue_mutex_);
    queue_.clear();
    queue_cv_.wait(lock, [this] { return !busy_; });
  }
  recent_points_.clear();
}

LocalMappingStats LocalMapper::stats() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  return stats_;
}

void LocalMapper::run() {
  for (;;) {
    KeyFramePtr kf;
    {
      std::unique_lock<std::mutex> lock(queue_mutex_);
      queue_cv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stop requested and drained
      kf = queue_.front();
      queue_.pop_front();
      busy_ = true;
    }
    process(kf);
    {
      std::lock_guard<std::mutex> lock(queue_mutex_);
      busy_ = false;
    }
    queue_cv_.notify_all();
  }
}

void LocalMapper::process(const KeyFramePtr& kf) {
  process_new_keyframe(kf);
  {
    std::lock_guard<std::mutex> lock(map_.mutex());
    cull_recent_points(*kf);
    create_new_points(kf);
    if (!has_queued()) search_in_neighbours(kf);
  }
  if (!has_queued()) {
    local_bundle_adjustment(kf);
    std::lock_guard<std::mutex> lock(map_.mutex());
    cull_keyframes(kf);
  }
  {
    std::lock_guard<std::mutex> lock(map_.mutex());
    if (!kf->bad()) map_.database().add(kf->id, kf->features.bow);
  }
  {
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.keyframes;
  }
  if (consumer_) consumer_->on_keyframe(kf, map_);
}

void LocalMapper::process_new_keyframe(const KeyFramePtr& kf) {
  std::lock_guard<std::mutex> lock(map_.mutex());
  kf->features.compute_bow(vocabulary_);  // normally done by tracking already
  for (std::size_t i = 0; i < kf->points.size(); ++i) {
    const MapPointPtr p = kf->points[i];
    if (!p) continue;
    if (p->bad()) {
      kf->points[i] = nullptr;
      continue;
    }
    if (!p->observed_by(kf->id)) {
      map_.add_observation(p, kf, static_cast<int>(i));
      p->update_normal_and_depth(*kf->pyramid);
      p->update_descriptor();
    } else {
      recent_points_.push_back(p);  // created by tracking from this keyframe's depth
    }
  }
  kf->update_connections();
  map_.add_keyframe(kf);
}

void LocalMapper::cull_recent_points(const KeyFrame& kf) {
  const int th_obs = options_.monocular ? 2 : 3;
  std::uint64_t culled = 0;
  for (auto it = recent_points_.begin(); it != recent_points_.end();) {
    const MapPointPtr& p = *it;
    if (p->bad()) {
      it = recent_points_.erase(it);
    } else if (p->found_ratio() < 0.25) {
      map_.erase_point(p);
      ++culled;
      it = recent_points_.erase(it);
    } else if (kf.id >= p->first_keyframe_id + 2 && p->num_observations() <= th_obs) {
      map_.erase_point(p);
      ++culled;
      it = recent_points_.erase(it);
    } else if (kf.id >= p->first_keyframe_id + 3) {
      it = recent_points_.erase(it);
    } else {
      ++it;
    }
  }
  std::lock_guard<std::mutex> lock(stats_mutex_);
  stats_.points_culled += culled;
}

namespace {

// The camera pose under which a point displaced by d projects as the undisplaced one does.
Eigen::Isometry3d shifted_by(const Eigen::Isometry3d& T_cw, const Eigen::Vector3d& d) {
  Eigen::Isometry3d T = T_cw;
  T.translation() += T_cw.linear() * d;
  return T;
}

// Reprojection test of a new point in one keyframe (chi-square, 2 or 3 dof).
bool reprojection_ok(const KeyFrame& kf, int i, const Eigen::Vector3d& X_w) {
  const Eigen::Vector3d Xc = kf.T_cw() * X_w;
  if (Xc.z() <= 0) return false;
  const SlamCamera& cam = *kf.camera;
  const auto k = static_cast<std::size_t>(i);
  const cv::KeyPoint& kp = kf.features.keys_un[k];
  const double sigma2 = kf.pyramid->sigma2[static_cast<std::size_t>(kp.octave)];
  const double inv_z = 1.0 / Xc.z();
  const double u = cam.fx * Xc.x() * inv_z + cam.cx, v = cam.fy * Xc.y() * inv_z + cam.cy;
  const double ex = u - kp.pt.x, ey = v - kp.pt.y;
  if (!kf.features.has_right(k)) return ex * ex + ey * ey <= 5.991 * sigma2;
  const double er = (u - cam.bf * inv_z) - kf.features.right_u[k];
  return ex * ex + ey * ey + er * er <= 7.8 * sigma2;
}

}  // namespace

void LocalMapper::create_new_points(const KeyFramePtr& kf) {
  const std::size_t nn = options_.triangulation_neighbours > 0
                             ? static_cast<std::size_t>(options_.triangulation_neighbours)
                             : (options_.monocular ? 20 : 10);
  const std::vector<KeyFramePtr> neighbours = kf->best_covisibles(nn);
  const OrbMatcher matcher(0.6, false);
  const SlamCamera& cam = *kf->camera;
  const ScalePyramid& pyr = *kf->pyramid;
  const Eigen::Matrix3d K = cam.K();
  const Eigen::Vector3d O1 = kf->center();
  const Eigen::Matrix3d R_wc1 = kf->T_wc().linear();
  const double ratio_factor = 1.5 * pyr.factor;
  const MotionFieldPtr field = map_.motion_field();
  std::uint64_t created = 0;

  for (std::size_t n = 0; n < neighbours.size(); ++n) {
    if (n > 0 && has_queued()) break;  // a newer keyframe waits: leave the rest to it
    const KeyFramePtr& kf2 = neighbours[n];
    if (kf2->bad()) continue;
    const Eigen::Vector3d O2 = kf2->center();
    const double baseline = (O2 - O1).norm();
    if (!options_.monocular) {
      if (baseline < kf2->camera->baseline) continue;
    } else {
      const double median_depth = kf2->scene_depth_quantile(2);
      if (median_depth <= 0 || baseline / median_depth < 0.01) continue;
    }
    const Eigen::Matrix3d F12 = fundamental_between(kf->T_cw(), kf2->T_cw(), K);
    std::vector<std::pair<int, int>> matches;
    matcher.search_for_triangulation(*kf, *kf2, F12, matches, false);
    const Eigen::Matrix3d R_wc2 = kf2->T_wc().linear();

    for (const auto& [i1, i2] : matches) {
      const auto k1 = static_cast<std::size_t>(i1), k2 = static_cast<std::size_t>(i2);
      const cv::KeyPoint& kp1 = kf->features.keys_un[k1];
      const cv::KeyPoint& kp2 = kf2->features.keys_un[k2];
      const bool stereo1 = kf->features.has_right(k1);
      const bool stereo2 = kf2->features.has_right(k2);
      const Eigen::Vector3d ray1 =
          R_wc1 * Eigen::Vector3d((kp1.pt.x - cam.cx) * cam.inv_fx, (kp1.pt.y - cam.cy) * cam.inv_fy, 1.0);
      const Eigen::Vector3d ray2 =
          R_wc2 * Eigen::Vector3d((kp2.pt.x - cam.cx) * cam.inv_fx, (kp2.pt.y - cam.cy) * cam.inv_fy, 1.0);
      const double cos_rays = ray1.dot(ray2) / (ray1.norm() * ray2.norm());
      double cos_stereo1 = 2.0, cos_stereo2 = 2.0;
      if (stereo1) cos_stereo1 = std::cos(2.0 * std::atan2(cam.baseline / 2, kf->features.depth[k1]));
      if (stereo2) cos_stereo2 = std::cos(2.0 * std::atan2(cam.baseline / 2, kf2->features.depth[k2]));
      const double cos_stereo = std::min(cos_stereo1, cos_stereo2);

      Eigen::Vector3d X;
      const bool by_rays = cos_rays < cos_stereo && cos_rays > 0 && (stereo1 || stereo2 || cos_rays < 0.9998);
      if (by_rays) {
        if (!triangulate_dlt(K, kf->T_cw(), kf2->T_cw(), Eigen::Vector2d(kp1.pt.x, kp1.pt.y),
                             Eigen::Vector2d(kp2.pt.x, kp2.pt.y), &X))
          continue;
      } else if (stereo1 && cos_stereo1 < cos_stereo2) {
        if (!kf->unproject(i1, &X)) continue;
      } else if (stereo2 && cos_stereo2 < cos_stereo1) {
        if (!kf2->unproject(i2, &X)) continue;
      } else {
        continue;  // too little parallax, no depth
      }
      if (!X.allFinite()) continue;
      // With a breathing model the point moved between the two views: it takes its neighbourhood's motion
      // and its rest position is triangulated with each camera shifted by the point's displacement then.
      PointMotionPtr motion;
      if (field) motion = field->interpolate(X);
      if (motion) {
        const Eigen::Vector3d d1 = motion->offset(kf->timestamp), d2 = motion->offset(kf2->timestamp);
        if (by_rays) {
          if (!triangulate_dlt(K, shifted_by(kf->T_cw(), d1), shifted_by(kf2->T_cw(), d2),
                               Eigen::Vector2d(kp1.pt.x, kp1.pt.y), Eigen::Vector2d(kp2.pt.x, kp2.pt.y), &X))
            continue;
        } else {
          X -= stereo1 && cos_stereo1 < cos_stereo2 ? d1 : d2;  // unprojected where it was at that view's time
        }
        if (!X.allFinite()) continue;
      }
      const Eigen::Vector3d X1 = motion ? Eigen::Vector3d(X + motion->offset(kf->timestamp)) : X;
      const Eigen::Vector3d X2 = motion ? Eigen::Vector3d(X + motion->offset(kf2->timestamp)) : X;
      if (!reprojection_ok(*kf, i1, X1) || !reprojection_ok(*kf2, i2, X2)) continue;
      // Scale consistency: the distance ratio must agree with the octave ratio.
      const double d1 = (X - O1).norm(), d2 = (X - O2).norm();
      if (d1 <= 0 || d2 <= 0) continue;
      const double ratio_distance = d2 / d1;
      const double ratio_octave =
          pyr.scale[static_cast<std::size_t>(kp1.octave)] / pyr.scale[static_cast<std::size_t>(kp2.octave)];
      if (ratio_distance * ratio_factor < ratio_octave || ratio_distance > ratio_octave * ratio_factor) continue;

      auto p = std::make_shared<MapPoint>(map_.new_point_id(), X, kf, kf->frame_id);
      p->motion = motion;
      p->colour = kf->features.colour_at(i1);
      map_.add_observation(p, kf, i1);
      map_.add_observation(p, kf2, i2);
      p->update_descriptor();
      p->update_normal_and_depth(pyr);
      map_.add_point(p);
      recent_points_.push_back(p);
      ++created;
    }
  }
  std::lock_guard<std::mutex> lock(stats_mutex_);
  stats_.points_created += created;
}

void LocalMapper::search_in_neighbours(const KeyFramePtr& kf) {
  const std::size_t nn = options_.monocular ? 20 : 10;
  std::vector<KeyFramePtr> targets;
  for (const KeyFramePtr& n : kf->best_covisibles(nn)) {
    if (n->bad() || n->fuse_target_for_keyframe == kf->id) continue;
    targets.push_back(n);
    n->fuse_target_for_keyframe = kf->id;
  }
  const std::size_t first_level = targets.size();
  for (std::size_t i = 0; i < first_level; ++i) {
    for (const KeyFramePtr& n2 : targets[i]->best_covisibles(5)) {
      if (n2->bad() || n2->fuse_target_for_keyframe == kf->id || n2->id == kf->id) continue;
      targets.push_back(n2);
      n2->fuse_target_for_keyframe = kf->id;
    }
  }
  const OrbMatcher matcher;
  const std::vector<MapPointPtr> own = kf->live_points();
  for (const KeyFramePtr& t : targets) matcher.fuse(t, own, map_);

  std::vector<MapPointPtr> candidates;
  for (const KeyFramePtr& t : targets) {
    for (const MapPointPtr& p : t->live_points()) {
      if (p->fuse_candidate_for_keyframe == kf->id) continue;
      p->fuse_candidate_for_keyframe = kf->id;
      candidates.push_back(p);
    }
  }
  matcher.fuse(kf, candidates, map_);

  for (const MapPointPtr& p : kf->live_points()) {
    p->update_descriptor();
    p->update_normal_and_depth(*kf->pyramid);
  }
  kf->update_connections();
}

void LocalMapper::local_bundle_adjustment(const KeyFramePtr& kf) {
  struct Obs {
    std::size_t point, camera;
    int feature;
  };
  std::vector<KeyFramePtr> cameras;  // local first, then fixed
  std::vector<MapPointPtr> points;
  std::vector<Obs> observations;
  std::size_t num_local = 0;
  std::uint64_t change_index = 0;
  BundleAdjustment ba(kf->camera->intrinsics());
  {
    std::lock_guard<std::mutex> lock(map_.mutex());
    if (kf->bad() || map_.num_keyframes() <= 2) return;
    change_index = map_.change_index();
    std::map<std::uint64_t, std::size_t> camera_index;
    auto add_camera = [&](const KeyFramePtr& k, bool fixed) {
      camera_index[k->id] = cameras.size();
      cameras.push_back(k);
      ba.add_camera(k->T_cw(), fixed);
    };
    kf->ba_local_for_keyframe = kf->id;
    std::vector<KeyFramePtr> local{kf};
    for (const KeyFramePtr& n : kf->covisibles()) {
      if (n->bad()) continue;
      n->ba_local_for_keyframe = kf->id;
      local.push_back(n);
    }
    for (const KeyFramePtr& k : local) add_camera(k, k->origin);
    num_local = cameras.size();
    for (const KeyFramePtr& k : local) {
      for (const MapPointPtr& p : k->live_points()) {
        if (p->ba_local_for_keyframe == kf->id) continue;
        p->ba_local_for_keyframe = kf->id;
        points.push_back(p);
      }
    }
    std::sort(points.begin(), points.end(), [](const MapPointPtr& a, const MapPointPtr& b) { return a->id < b->id; });
    for (const MapPointPtr& p : points) {
      for (const auto& [kf_id, obs] : p->observations()) {
        const KeyFramePtr& k = obs.keyframe;
        if (k->bad() || k->ba_local_for_keyframe == kf->id || k->ba_fixed_for_keyframe == kf->id) continue;
        k->ba_fixed_for_keyframe = kf->id;
        add_camera(k, true);
      }
    }
    for (std::size_t pi = 0; pi < points.size(); ++pi) {
      const MapPointPtr& p = points[pi];
      ba.add_point(p->position, false);
      for (const auto& [kf_id, obs] : p->observations()) {
        const auto it = camera_index.find(kf_id);
        if (it == camera_index.end()) continue;
        const KeyFrame& k = *obs.keyframe;
        const auto f = static_cast<std::size_t>(obs.index);
        const cv::KeyPoint& kp = k.features.keys_un[f];
        Observation o;
        o.camera = static_cast<int>(it->second);
        o.point = static_cast<int>(pi);
        o.pixel = Eigen::Vector2d(kp.pt.x, kp.pt.y);
        o.right_u = k.features.observation_right_u(f);
        o.inv_sigma2 = k.pyramid->inv_sigma2[static_cast<std::size_t>(kp.octave)];
        if (p->motion) o.point_offset = p->motion->offset(k.timestamp);
        ba.add_observation(o);
        observations.push_back({pi, it->second, obs.index});
      }
    }
  }
  if (observations.empty()) return;

  const auto t0 = std::chrono::steady_clock::now();
  BundleAdjustmentOptions opts;
  opts.max_iterations = options_.ba_iterations;
  const BundleAdjustmentReport report = ba.solve(opts);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  {
    std::lock_guard<std::mutex> lock(map_.mutex());
    // A change of world frame (kinematic scale) while solving makes the result stale.
    if (map_.change_index() != change_index) return;
    for (std::size_t i = 0; i < observations.size() && i < report.outliers.size(); ++i) {
      if (!report.outliers[i]) continue;
      const MapPointPtr& p = points[observations[i].point];
      const KeyFramePtr& k = cameras[observations[i].camera];
      if (p->bad() || k->bad()) continue;
      if (p->index_in(k->id) == observations[i].feature) map_.erase_observation(p, *k);
    }
    for (std::size_t c = 0; c < num_local; ++c)
      if (!cameras[c]->bad() && !cameras[c]->origin) cameras[c]->set_pose(ba.camera(static_cast<int>(c)));
    for (std::size_t pi = 0; pi < points.size(); ++pi) {
      const MapPointPtr& p = points[pi];
      if (p->bad()) continue;
      p->position = ba.point(static_cast<int>(pi));
      p->update_normal_and_depth(*kf->pyramid);
    }
  }
  std::lock_guard<std::mutex> lock(stats_mutex_);
  ++stats_.local_ba_runs;
  stats_.local_ba_ms_total += ms;
}

void LocalMapper::cull_keyframes(const KeyFramePtr& kf) {
  constexpr int kThObs = 3;
  std::uint64_t culled = 0;
  const std::vector<KeyFramePtr> local = kf->covisibles();
  for (const KeyFramePtr& k : local) {
    if (k->bad() || k->origin || k->not_erase || k == kf) continue;
    const double th_depth = k->camera->th_depth;
    int redundant = 0, total = 0;
    for (std::size_t i = 0; i < k->points.size(); ++i) {
      const MapPointPtr& p = k->points[i];
      if (!p || p->bad()) continue;
      if (!options_.monocular) {
        const float z = k->features.depth[i];
        if (z <= 0 || z > th_depth) continue;
      }
      ++total;
      if (p->num_observations() <= kThObs) continue;
      const int level = k->features.keys_un[i].octave;
      int observers = 0;
      for (const auto& [other_id, obs] : p->observations()) {
        if (other_id == k->id) continue;
        const int other_level = obs.keyframe->features.keys_un[static_cast<std::size_t>(obs.index)].octave;
        if (other_level <= level + 1 && ++observers >= kThObs) break;
      }
      if (observers >= kThObs) ++redundant;
    }
    if (total > 0 && redundant > options_.keyframe_redundancy * total && map_.erase_keyframe(k)) ++culled;
  }
  std::lock_guard<std::mutex> lock(stats_mutex_);
  stats_.keyframes_culled += culled;
}

}  // namespace mspipe::slam
