#include "tracking/tracking.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <unordered_map>

#include "features/hamming.hpp"
#include "geometry/bundle_adjustment.hpp"
#include "geometry/multi_motion_initializer.hpp"
#include "geometry/two_view_initializer.hpp"
#include "tracking/frame_pose.hpp"
#include "tracking/kinematic_scale.hpp"
#include "tracking/orb_matcher.hpp"

namespace mspipe::slam {
namespace {
// A frame from before the map has no motion model to check it against: as
// many inliers as right after a relocalisation.
constexpr int kBackfillMinInliers = 50;
// Relocalisation from the arm's pose: the keyframes it searches, and how far
// their viewing direction may be from the arm's camera's.
constexpr std::size_t kArmPriorKeyframes = 5;
constexpr double kArmPriorMaxAngleRad = 30.0 * M_PI / 180.0;
}  // namespace

const char* to_string(TrackingState state) {
  switch (state) {
    case TrackingState::kNotInitialized:
      return "not_initialized";
    case TrackingState::kOk:
      return "ok";
    case TrackingState::kLost:
      return "lost";
  }
  return "?";
}

std::string TrackingOptions::validate() const {
  std::ostringstream why;
  if (!(homography_ratio > 0 && homography_ratio < 1))
    why << "homography_ratio = " << homography_ratio << " must be in (0, 1)";
  else if (init_min_features < 8)
    why << "init_min_features = " << init_min_features << " must be >= 8";
  else if (init_min_matches < 8)
    why << "init_min_matches = " << init_min_matches << " must be >= 8";
  else if (init_window_px <= 0)
    why << "init_window_px = " << init_window_px << " must be > 0";
  else if (init_max_octave < 0)
    why << "init_max_octave = " << init_max_octave << " is below the minimum 0";
  else if (init_ransac_iterations < 1)
    why << "init_ransac_iterations = " << init_ransac_iterations << " must be >= 1";
  else if (init_max_motions < 1)
    why << "init_max_motions = " << init_max_motions << " must be >= 1";
  else if (!(init_min_parallax_deg >= 0))
    why << "init_min_parallax_deg = " << init_min_parallax_deg << " must be >= 0";
  else if (init_min_triangulated < 8)
    why << "init_min_triangulated = " << init_min_triangulated << " must be >= 8";
  else if (init_min_map_points < 8)
    why << "init_min_map_points = " << init_min_map_points << " must be >= 8";
  else if (init_backfill_frames < 0)
    why << "init_backfill_frames = " << init_backfill_frames << " must be >= 0";
  else if (stereo_init_min_points < 8)
    why << "stereo_init_min_points = " << stereo_init_min_points << " must be >= 8";
  else if (!(keyframe_min_shift_px >= 0))
    why << "keyframe_min_shift_px = " << keyframe_min_shift_px << " must be >= 0";
  else if (!(occluder_depth_ratio >= 0 && occluder_depth_ratio < 1))
    why << "occluder_depth_ratio = " << occluder_depth_ratio << " is outside [0, 1)";
  else if (!(keyframe_lost_ratio > 0 && keyframe_lost_ratio <= 1))
    why << "keyframe_lost_ratio = " << keyframe_lost_ratio << " is outside (0, 1]";
  else if (max_frames_between_keyframes < 1)
    why << "max_frames_between_keyframes = " << max_frames_between_keyframes << " must be >= 1";
  else if (min_frames_between_keyframes < 0)
    why << "min_frames_between_keyframes = " << min_frames_between_keyframes << " must be >= 0";
  else if (!(motion_model_max_gap_s > 0))
    why << "motion_model_max_gap_s = " << motion_model_max_gap_s << " must be > 0";
  else if (!std::isfinite(new_map_after_lost_s))
    why << "new_map_after_lost_s = " << new_map_after_lost_s << " must be a number (negative: never)";
  else if (!(kinematic_noise_m > 0))
    why << "kinematic_noise_m = " << kinematic_noise_m << " must be > 0";
  else if (const std::string b = breathing.validate(); breathing.enabled && !b.empty())
    why << "breathing." << b;
  return why.str();
}

struct Tracker::InitialView {
  SlamFrame frame;
  std::vector<cv::Point2f> prev_matched;
  std::vector<int> matches;  // init feature -> current feature
  std::optional<Eigen::Isometry3d> kinematics;
  SlamFrame previous;  // the frame before the current one: what the filters match against
};

Tracker::Tracker(Map& map, const BowVocabulary& vocabulary, LocalMapper& mapper, FeatureFilterStack* filters,
                 const TrackingOptions& options)
    : map_(map), vocabulary_(vocabulary), mapper_(mapper), filters_(filters), options_(options) {
  kinematic_sigma_ = options_.kinematic_noise_m;
  if (options_.breathing.enabled) {
    // A monocular camera measures rays only (breathing_compensation.hpp).
    BreathingCompensationOptions b = options_.breathing;
    b.from_rays = options_.mode == SensorMode::kMonocular;
    breathing_ = std::make_unique<BreathingCompensator>(b);
  }
}

Tracker::~Tracker() = default;

std::optional<Eigen::Isometry3d> Tracker::pose_of(const TrajectoryRecord& record) const {
  if (!record.tracked || !record.reference) return std::nullopt;
  if (record.refined_T_cw) return record.refined_T_cw;
  KeyFramePtr ref = record.reference;
  Eigen::Isometry3d T = record.T_c_r;
  while (ref->bad()) {
    T = T * ref->T_c_parent;
    ref = ref->parent();
    if (!ref) return std::nullopt;
  }
  return T * ref->T_cw();
}

bool Tracker::map_in_robot_world(std::uint32_t map_id) const { return robot_world_maps_.count(map_id) > 0; }

std::set<std::uint32_t> Tracker::final_world() const {
  std::map<std::uint32_t, std::size_t> tracked;
  for (const TrajectoryRecord& r : records_)
    if (r.tracked) ++tracked[r.map_id];
  std::uint32_t main = map_.active_map();
  std::size_t most = 0;
  for (const auto& [id, n] : tracked)
    if (n > most) main = id, most = n;
  std::set<std::uint32_t> world{main};
  if (map_in_robot_world(main)) world.insert(robot_world_maps_.begin(), robot_world_maps_.end());
  return world;
}

void Tracker::follow_map_merges() {
  const std::vector<MapMerge>& merges = map_.merges();
  for (; merges_followed_ < merges.size(); ++merges_followed_) {
    const MapMerge& m = merges[merges_followed_];
    // A record's pose is relative to its reference keyframe, whose camera
    // frame the merge's similarity scaled (monocular).
    std::set<std::uint64_t> culled_done;
    for (TrajectoryRecord& r : records_) {
      if (r.map_id != m.from) continue;
      r.map_id = m.into;
      r.T_c_r.translation() *= m.S.s;
      for (KeyFramePtr k = r.reference; k && k->bad(); k = k->parent()) {
        if (!culled_done.insert(k->id).second) break;
        k->T_c_parent.translation() *= m.S.s;
      }
    }
    if (map_.active_map() == m.into) {
      velocity_.translation() *= m.S.s;
      has_velocity_ = false;  // the last frame's pose is in the old world
      switch_to_map(m.into);  // and its scale is the merged map's
    }
    map_scales_.erase(m.from);
  }
}

void Tracker::rebase_records_on_live_keyframes() {
  // A culled keyframe keeps its features and its images (1.2 MB at 640x480)
  // while anything refers to it, and every frame tracked against it does:
  // without this the memory grew by a keyframe's worth at every culling, about
  // 250 KB per frame on a revisited path (the soak, docs/reliability.md).
  // Only when something was culled since the last pass: the scan is over every frame.
  if (map_.keyframes_erased() == records_rebased_at_erasures_) return;
  records_rebased_at_erasures_ = map_.keyframes_erased();
  for (TrajectoryRecord& r : records_) {
    while (r.reference && r.reference->bad()) {
      r.T_c_r = r.T_c_r * r.reference->T_c_parent;
      r.reference = r.reference->parent();
    }
  }
}

FrameTrackingInfo Tracker::track(SlamFrame frame, const std::optional<Eigen::Isometry3d>& kinematics,
                                 double kinematic_sigma_m, const Frame* source) {
  kinematic_sigma_ = kinematic_sigma_m > 0 ? kinematic_sigma_m : options_.kinematic_noise_m;
  FrameTrackingInfo info;
  info.frame_id = frame.id;
  info.timestamp = frame.timestamp;
  info.features = static_cast<int>(frame.size());
  info.rejected_mask = frame.features.rejected_by_mask;
  info.rejected_by_filter.assign(filters_ ? filters_->names().size() : 0, 0);
  std::vector<KeyFramePtr> new_keyframes;
  bool need_reset = false, need_new_map = false;
  {
    std::lock_guard<std::mutex> lock(map_.mutex());
    current_ = std::move(frame);
    source_ = source;
    filters_ran_ = false;
    follow_map_merges();
    // After a loss the old maps stay: the view may come back to one of them
    // before the new map exists.
    bool relocalized_now = false;
    if (state_ == TrackingState::kNotInitialized && map_.num_keyframes() > 0 && relocalize_current(kinematics)) {
      init_.reset();
      before_map_.clear();
      state_ = TrackingState::kLost;
      relocalized_now = true;
    }
    if (state_ == TrackingState::kNotInitialized) {
      if (options_.mode == SensorMode::kMonocular) {
        monocular_initialization(kinematics, kinematic_sigma_, new_keyframes, info);
        if (state_ == TrackingState::kOk)
          track_frames_before_map(kinematics);
        else
          remember_frame_before_map(kinematics);
      } else
        stereo_initialization(kinematics, new_keyframes, info);
    } else {
      bool ok = false;
      if (state_ == TrackingState::kOk) {
        replace_in_last_frame();
        const bool long_gap = has_last_ && current_.timestamp - last_.timestamp > options_.motion_model_max_gap_s;
        if (!has_velocity_ || (relocalized_ && current_.id < last_reloc_frame_id_ + 2)) {
          ok = track_reference_keyframe(info);
        } else {
          ok = track_with_motion_model(info, long_gap);
          if (!ok) ok = track_reference_keyframe(info);
        }
        // After a long gap the view may have moved beyond the reference
        // keyframe: relocalisation (every map) before counting it lost.
        if (!ok && long_gap) ok = relocalize_current(kinematics);
      } else {
        ok = relocalized_now || relocalize_current(kinematics);
      }
      if (!current_.reference) current_.reference = reference_kf_;
      if (ok) ok = track_local_map(info);
      if (ok) mark_occluders();
      if (!ok && (state_ == TrackingState::kOk || std::isnan(lost_since_))) lost_since_ = current_.timestamp;
      state_ = ok ? TrackingState::kOk : TrackingState::kLost;
      if (ok) {
        if (has_last_ && last_.has_pose()) {
          velocity_ = current_.T_cw() * last_.T_wc();
          has_velocity_ = true;
        } else {
          has_velocity_ = false;
        }
        if (need_new_keyframe()) {
          new_keyframes.push_back(create_new_keyframe(kinematics));
          info.keyframe = true;
        }
        // Outliers of the pose optimisation are not carried to the next frame.
        for (std::size_t i = 0; i < current_.points.size(); ++i)
          if (current_.points[i] && current_.outliers[i]) current_.points[i] = nullptr;
      } else {
        has_velocity_ = false;
        if (map_.num_keyframes_in(map_.active_map()) <= 5)
          need_reset = true;  // too young a map to relocalise in
        else if (options_.new_map_after_lost_s >= 0 &&
                 current_.timestamp - lost_since_ >= options_.new_map_after_lost_s - 1e-9)
          need_new_map = true;
      }
    }

    // The breathing model learns from the tracked points with a measured camera pose.
    if (breathing_ && kinematics && state_ == TrackingState::kOk && current_.has_pose() && scale_ > 0) {
      breathing_->record(current_, *kinematics, scale_, kinematic_sigma_, kinematic_rotation_sigma_);
      if (breathing_->due(current_.timestamp)) {
        if (const std::optional<Sim3> world = breathing_->fit(map_, current_.timestamp, scale_)) {
          apply_world_transform(*world);  // into the world of the fitted centres (see fit())
          breathing_->install(map_);
        }
      }
    }

    TrajectoryRecord r;
    r.frame_id = current_.id;
    r.timestamp = current_.timestamp;
    if (kinematics) {
      r.has_kinematics = true;
      r.kinematic_T_world_camera = *kinematics;
    }
    if (state_ == TrackingState::kOk && current_.has_pose() && current_.reference) fill_record(r);
    records_.push_back(std::move(r));
    rebase_records_on_live_keyframes();

    info.state = state_;
    info.has_pose = state_ == TrackingState::kOk && current_.has_pose();
    if (info.has_pose) info.T_cw = current_.T_cw();
    if (state_ != TrackingState::kNotInitialized) {
      last_ = current_;
      has_last_ = true;
    }
  }
  if (!new_keyframes.empty()) {
    const auto t_map = std::chrono::steady_clock::now();
    for (const KeyFramePtr& kf : new_keyframes) mapper_.insert_keyframe(kf);
    info.mapping_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_map).count();
  }
  if (need_reset) reset();
  if (need_new_map) start_new_map();
  if (options_.mode == SensorMode::kMonocular && options_.kinematic_refinement && kinematics &&
      !new_keyframes.empty() && state_ == TrackingState::kOk)
    refine_kinematic_alignment();
  return info;
}

void Tracker::fill_record(TrajectoryRecord& r) const {
  r.tracked = true;
  r.reference = current_.reference;
  r.map_id = current_.reference->map_id;
  r.T_c_r = current_.T_cw() * current_.reference->T_wc();
  r.matches.clear();
  if (!breathing_) return;
  for (std::size_t i = 0; i < current_.points.size(); ++i) {
    const MapPointPtr& p = current_.points[i];
    if (!p || current_.outliers[i]) continue;
    const cv::KeyPoint& kp = current_.features.keys_un[i];
    r.matches.push_back({p, Eigen::Vector2d(kp.pt.x, kp.pt.y), current_.features.observation_right_u(i),
                         current_.pyramid->inv_sigma2[static_cast<std::size_t>(kp.octave)]});
  }
}

// --- initialisation ---------------------------------------------------------------
void Tracker::remember_frame_before_map(const std::optional<Eigen::Isometry3d>& kinematics) {
  if (options_.init_backfill_frames <= 0) return;
  FrameBeforeMap f{current_, kinematics};
  // Matching by projection needs the features only; the images (1.2 MB per
  // frame at 640x480) are let go.
  f.frame.features.grey.release();
  f.frame.features.colour.release();
  before_map_.push_back(std::move(f));
  while (before_map_.size() > static_cast<std::size_t>(options_.init_backfill_frames)) before_map_.pop_front();
}

void Tracker::track_frames_before_map(const std::optional<Eigen::Isometry3d>& kinematics) {
  if (before_map_.empty() || map_.origins.empty()) return;
  const KeyFramePtr origin = map_.origins.back();  // the first view, kf1
  // Records are in frame order; the remembered frames are among the last.
  auto record_of = [this](std::uint64_t frame_id) -> TrajectoryRecord* {
    for (auto it = records_.rbegin(); it != records_.rend(); ++it)
      if (it->frame_id == frame_id) return &*it;
    return nullptr;
  };
  SlamFrame newest = std::move(current_);
  Eigen::Isometry3d next_T_cw = newest.T_cw();
  std::optional<Eigen::Isometry3d> next_kinematics = kinematics;
  int failures_in_a_row = 0;
  for (auto it = before_map_.rbegin(); it != before_map_.rend() && failures_in_a_row < 3; ++it) {
    current_ = std::move(it->frame);
    current_.reference = origin;
    TrajectoryRecord* record = record_of(current_.id);
    if (!record) continue;
    if (current_.id == origin->frame_id) {
      current_.set_pose(origin->T_cw());
      fill_record(*record);
      ++backfilled_frames_;
      next_T_cw = origin->T_cw();
      next_kinematics = it->kinematics;
      failures_in_a_row = 0;
      continue;
    }
    // From the successor's pose (a frame's motion is small beside the search
    // window); failing that from it moved by the arm's measured motion, which
    // carries the arm's noise (about a millimetre) but spans any gap.
    std::vector<Eigen::Isometry3d> guesses = {next_T_cw};
    if (it->kinematics && next_kinematics) guesses.push_back(it->kinematics->inverse() * *next_kinematics * next_T_cw);
    bool ok = false;
    for (const Eigen::Isometry3d& guess : guesses) {
      current_.set_pose(guess);
      std::fill(current_.points.begin(), current_.points.end(), nullptr);
      current_.outliers.assign(current_.size(), false);
      for (const MapPointPtr& p : local_points_)  // a failed guess's matches are free again
        if (p->last_seen_frame == current_.id) p->last_seen_frame = kNoId;
      // A wide search from the guess, then the usual narrow one from the pose it gave.
      ok = true;
      for (const double th : {5.0, 1.0}) {
        search_local_points_within(th);
        optimize_current_pose();
        if (discard_outliers() < kBackfillMinInliers) {
          ok = false;
          break;
        }
      }
      if (ok) break;
    }
    if (!ok) {
      ++failures_in_a_row;
      continue;
    }
    for (const MapPointPtr& p : current_.points)
      if (p) ++p->found;
    fill_record(*record);
    ++backfilled_frames_;
    next_T_cw = current_.T_cw();
    next_kinematics = it->kinematics;
    failures_in_a_row = 0;
  }
  before_map_.clear();
  current_ = std::move(newest);
}

void Tracker::monocular_initialization(const std::optional<Eigen::Isometry3d>& kinematics, double sigma,
                                       std::vector<KeyFramePtr>& new_keyframes, FrameTrackingInfo& info) {
  if (!init_) {
    if (static_cast<int>(current_.size()) > options_.init_min_features) {
      init_ = std::make_unique<InitialView>();
      init_->frame = current_;
      init_->prev_matched.reserve(current_.size());
      for (const cv::KeyPoint& k : current_.features.keys_un) init_->prev_matched.push_back(k.pt);
      init_->matches.assign(current_.size(), -1);
      init_->kinematics = kinematics;
      init_->previous = current_;
    }
    return;
  }
  if (static_cast<int>(current_.size()) <= options_.init_min_features) {
    init_.reset();
    return;
  }
  const OrbMatcher matcher(0.9, true);
  // Level 0 first, as ORB-SLAM2; the next levels only when level 0 alone is
  // short of the matches needed (instruments occluding the first view): with
  // more matches the initialisation succeeds at the first pair with enough
  // parallax, which on breathing tissue came too early (see tracking.hpp).
  const std::vector<cv::Point2f> search_centres = init_->prev_matched;
  int n = matcher.search_for_initialization(init_->frame, current_, init_->prev_matched, init_->matches,
                                            options_.init_window_px, 0);
  if (n < options_.init_min_matches && options_.init_max_octave > 0) {
    init_->prev_matched = search_centres;
    n = matcher.search_for_initialization(init_->frame, current_, init_->prev_matched, init_->matches,
                                          options_.init_window_px, options_.init_max_octave);
  }
  info.matches = n;
  if (n < options_.init_min_matches) {
    init_.reset();  // the next frame becomes the first view
    return;
  }
  // The filters judge this frame against the one before it, as in tracking:
  // on the pair (first view, current) a geometric filter's F or H reads the
  // parallax this pair must build up as motion (measured: 15-25 % of the
  // static matches rejected, initialisation delayed by up to 230 frames).
  // The two-view initialiser, itself a robust F/H test, sees every match;
  // rejected features are kept out of the initial map, hence out of the
  // bundle adjustment that refines the initial pose.
  run_filters(&init_->previous, info);
  init_->previous = current_;

  std::vector<cv::Point2f> x1, x2;
  std::vector<int> which;  // init feature index per pair
  for (std::size_t i = 0; i < init_->matches.size(); ++i) {
    const int j = init_->matches[i];
    if (j < 0) continue;
    x1.push_back(init_->frame.features.keys_un[i].pt);
    x2.push_back(current_.features.keys_un[static_cast<std::size_t>(j)].pt);
    which.push_back(static_cast<int>(i));
  }
  if (static_cast<int>(x1.size()) < options_.init_min_matches) return;
  TwoViewOptions two_view;
  two_view.ransac_iterations = options_.init_ransac_iterations;
  two_view.homography_ratio = options_.homography_ratio;
  two_view.min_parallax_deg = options_.init_min_parallax_deg;
  two_view.min_triangulated = options_.init_min_triangulated;
  two_view.seed = options_.seed + current_.id;
  MultiMotionOptions multi;
  multi.two_view = two_view;
  multi.max_motions = options_.init_max_motions;
  std::optional<Eigen::Isometry3d> T_2_1_arm;  // x_2 = T x_1, from the arm's camera poses
  if (init_->kinematics && kinematics) T_2_1_arm = kinematics->inverse() * *init_->kinematics;
  const MultiMotionResult motions = initialize_two_view_multi_motion(
      x1, x2, current_.camera->K(), cv::Size(current_.camera->model.width, current_.camera->model.height), multi,
      T_2_1_arm);
  if (!motions.success) return;
  const TwoViewResult& result = motions.chosen;

  std::vector<int> matches(init_->matches.size(), -1);
  std::vector<Eigen::Vector3d> points(init_->matches.size(), Eigen::Vector3d::Zero());
  // The first view is never filtered (it has no previous frame); its
  // matches are judged on the current side, where the motion shows. When
  // what the filters leave is too small for a map while the chosen motion's
  // points are not (an initialisation pair holds few matches), the map is
  // made of all of them, as without a filter: the points are the inliers of
  // the motion chosen as the tissue's, and a filter must not hold the
  // initialisation back (tracking filters from the next frame on).
  int triangulated = 0, unrejected = 0;
  for (std::size_t k = 0; k < which.size(); ++k) {
    if (!result.triangulated[k]) continue;
    ++triangulated;
    const auto i = static_cast<std::size_t>(which[k]);
    if (!current_.features.rejected[static_cast<std::size_t>(init_->matches[i])]) ++unrejected;
  }
  const bool overrule = unrejected < options_.init_min_map_points && triangulated >= options_.init_min_map_points;
  int kept = 0;
  for (std::size_t k = 0; k < which.size(); ++k) {
    if (!result.triangulated[k]) continue;
    const auto i = static_cast<std::size_t>(which[k]);
    const auto j = static_cast<std::size_t>(init_->matches[i]);
    if (current_.features.rejected[j]) {
      if (!overrule) continue;
      current_.features.rejected[j] = 0;
    }
    matches[i] = init_->matches[i];
    points[i] = result.points[k];
    ++kept;
  }
  if (create_initial_monocular_map(matches, points, result.T_2_1, kinematics, sigma, new_keyframes)) {
    info.initialized_here = true;
    info.matches = kept;
    if (overrule) ++filter_overruled_initializations_;
  }
}

bool Tracker::create_initial_monocular_map(const std::vector<int>& matches, const std::vector<Eigen::Vector3d>& points,
                                           const Eigen::Isometry3d& T_21,
                                           const std::optional<Eigen::Isometry3d>& kinematics, double sigma,
                                           std::vector<KeyFramePtr>& new_keyframes) {
  SlamFrame& first = init_->frame;
  first.set_pose(Eigen::Isometry3d::Identity());
  current_.set_pose(T_21);
  auto kf1 = std::make_shared<KeyFrame>(map_.new_keyframe_id(), first);
  auto kf2 = std::make_shared<KeyFrame>(map_.new_keyframe_id(), current_);
  kf1->origin = true;
  kf1->features.compute_bow(vocabulary_);
  kf2->features.compute_bow(vocabulary_);
  if (init_->kinematics) {
    kf1->has_kinematics = true;
    kf1->kinematic_T_world_camera = *init_->kinematics;
  }
  if (kinematics) {
    kf2->has_kinematics = true;
    kf2->kinematic_T_world_camera = *kinematics;
  }
  std::fill(kf1->points.begin(), kf1->points.end(), nullptr);
  std::fill(kf2->points.begin(), kf2->points.end(), nullptr);
  map_.add_keyframe(kf1);
  map_.add_keyframe(kf2);
  std::fill(current_.points.begin(), current_.points.end(), nullptr);
  std::vector<MapPointPtr> mps;  // the new map's (others of the Atlas stay as they are)
  for (std::size_t i = 0; i < matches.size(); ++i) {
    const int j = matches[i];
    if (j < 0) continue;
    auto p = std::make_shared<MapPoint>(map_.new_point_id(), points[i], kf2, current_.id);
    mps.push_back(p);
    p->colour = kf1->features.colour_at(static_cast<int>(i));
    map_.add_observation(p, kf1, static_cast<int>(i));
    map_.add_observation(p, kf2, j);
    p->update_descriptor();
    p->update_normal_and_depth(*kf1->pyramid);
    current_.points[static_cast<std::size_t>(j)] = p;
    map_.add_point(p);
  }
  kf1->update_connections();
  kf2->update_connections();

  // Initial BA over both views (the first fixed).
  {
    BundleAdjustment ba(current_.camera->intrinsics());
    ba.add_camera(kf1->T_cw(), true);
    ba.add_camera(kf2->T_cw(), false);
    for (std::size_t k = 0; k < mps.size(); ++k) {
      ba.add_point(mps[k]->position, false);
      for (const auto& [kf_id, obs] : mps[k]->observations()) {
        const cv::KeyPoint& kp = obs.keyframe->features.keys_un[static_cast<std::size_t>(obs.index)];
        Observation o;
        o.camera = kf_id == kf1->id ? 0 : 1;
        o.point = static_cast<int>(k);
        o.pixel = Eigen::Vector2d(kp.pt.x, kp.pt.y);
        o.inv_sigma2 = kf1->pyramid->inv_sigma2[static_cast<std::size_t>(kp.octave)];
        ba.add_observation(o);
      }
    }
    BundleAdjustmentOptions opts;
    opts.max_iterations = 20;
    opts.remove_outliers_and_refine = false;
    ba.solve(opts);
    kf2->set_pose(ba.camera(1));
    for (std::size_t k = 0; k < mps.size(); ++k) mps[k]->position = ba.point(static_cast<int>(k));
  }

  const double median_depth = kf1->scene_depth_quantile(2);
  if (median_depth <= 0 || kf2->tracked_points(1) < options_.init_min_map_points) {
    if (map_.map_ids().size() > 1)
      map_.erase_map(map_.active_map());
    else
      map_.clear();
    init_.reset();
    return false;
  }
  // Scale: eq. 6.3 with the measured poses, else median depth 1 (ORB-SLAM).
  double s = 1.0 / median_depth;
  Sim3 S;
  if (init_->kinematics && kinematics) {
    const double ks = kinematic_scale(*init_->kinematics, *kinematics, kf2->T_cw());
    if (ks > 0) {
      s = ks;
      scale_relative_std_ = kinematic_scale_relative_std(*init_->kinematics, *kinematics, sigma);
      S.R = init_->kinematics->linear();
      S.t = init_->kinematics->translation();
      robot_world_maps_.insert(map_.active_map());
    }
  }
  S.s = s;
  map_.transform(S, map_.active_map());
  initial_scale_ = scale_ = s;
  ++initializations_;

  current_.set_pose(kf2->T_cw());
  current_.reference = kf2;
  new_keyframes = {kf1, kf2};
  map_.origins.push_back(kf1);
  last_kf_ = kf2;
  reference_kf_ = kf2;
  last_kf_frame_id_ = current_.id;
  peak_inliers_since_keyframe_ = 0;
  local_keyframes_ = {kf2, kf1};
  local_points_ = std::move(mps);
  state_ = TrackingState::kOk;
  has_velocity_ = false;
  init_.reset();
  return true;
}

void Tracker::stereo_initialization(const std::optional<Eigen::Isometry3d>& kinematics,
                                    std::vector<KeyFramePtr>& new_keyframes, FrameTrackingInfo& info) {
  int with_depth = 0;
  for (float z : current_.features.depth)
    if (z > 0) ++with_depth;
  if (with_depth < options_.stereo_init_min_points) return;
  run_filters(nullptr, info);
  current_.set_pose(kinematics ? kinematics->inverse() : Eigen::Isometry3d::Identity());
  if (kinematics) robot_world_maps_.insert(map_.active_map());
  auto kf = std::make_shared<KeyFrame>(map_.new_keyframe_id(), current_);
  kf->origin = true;
  kf->features.compute_bow(vocabulary_);
  if (kinematics) {
    kf->has_kinematics = true;
    kf->kinematic_T_world_camera = *kinematics;
  }
  map_.add_keyframe(kf);
  int created = 0;
  local_points_.clear();
  for (std::size_t i = 0; i < current_.size(); ++i) {
    if (current_.features.depth[i] <= 0 || current_.features.rejected[i]) continue;
    Eigen::Vector3d X;
    if (!current_.unproject(static_cast<int>(i), &X)) continue;
    auto p = std::make_shared<MapPoint>(map_.new_point_id(), X, kf, current_.id);
    p->colour = kf->features.colour_at(static_cast<int>(i));
    map_.add_observation(p, kf, static_cast<int>(i));
    p->update_descriptor();
    p->update_normal_and_depth(*kf->pyramid);
    map_.add_point(p);
    current_.points[i] = p;
    local_points_.push_back(p);
    ++created;
  }
  new_keyframes.push_back(kf);
  map_.origins.push_back(kf);
  last_kf_ = kf;
  reference_kf_ = kf;
  current_.reference = kf;
  last_kf_frame_id_ = current_.id;
  peak_inliers_since_keyframe_ = 0;
  local_keyframes_ = {kf};
  initial_scale_ = scale_ = 1.0;
  ++initializations_;
  state_ = TrackingState::kOk;
  has_velocity_ = false;
  info.initialized_here = true;
  info.inliers = created;
  info.keyframe = true;
}

// --- tracking ---------------------------------------------------------------------

void Tracker::replace_in_last_frame() {
  for (MapPointPtr& p : last_.points) {
    if (!p) continue;
    while (p && p->bad() && p->replaced_by) p = p->replaced_by;
    if (p && p->bad()) p = nullptr;
  }
}

void Tracker::update_last_frame() {
  if (records_.empty()) return;
  const TrajectoryRecord& r = records_.back();
  if (r.frame_id != last_.id) return;
  if (const auto T = pose_of(r)) last_.set_pose(*T);
}

int Tracker::optimize_current_pose() { return optimize_frame_pose(current_); }

int Tracker::discard_outliers() {
  int n = 0;
  for (std::size_t i = 0; i < current_.points.size(); ++i) {
    MapPointPtr& p = current_.points[i];
    if (!p) continue;
    if (current_.outliers[i]) {
      p->last_seen_frame = current_.id;
      p = nullptr;
      current_.outliers[i] = false;
    } else if (p->num_observations() > 0) {
      ++n;
    }
  }
  return n;
}

bool Tracker::track_reference_keyframe(FrameTrackingInfo& info) {
  if (!reference_kf_ || !has_last_) return false;
  current_.features.compute_bow(vocabulary_);
  const OrbMatcher matcher(0.7, true);
  std::vector<MapPointPtr> matches;
  const int n = matcher.search_by_bow(*reference_kf_, current_, matches);
  info.matches = n;
  if (n >= 15) {
    current_.points = matches;
    current_.set_pose(last_.T_cw());
    run_filters(&last_, info);
    optimize_current_pose();
    if (discard_outliers() >= 10) return true;
  }
  return track_reference_keyframe_by_pnp(info);
}

bool Tracker::track_reference_keyframe_by_pnp(FrameTrackingInfo& info) {
  // The last pose is too far off (or the BoW nodes too narrow) after a large
  // motion: match every descriptor of the reference keyframe and its best
  // covisibles, and find the pose without a prior (PnP RANSAC).
  constexpr std::size_t kCovisibles = 5;
  constexpr int kMinMatches = 15;  // as for the BoW search
  constexpr int kMinInliers = 10;  // as for the pose optimisation from a prior
  std::vector<KeyFramePtr> keyframes{reference_kf_};
  for (const KeyFramePtr& k : reference_kf_->best_covisibles(kCovisibles))
    if (!k->bad()) keyframes.push_back(k);
  const OrbMatcher matcher(0.8, true);
  std::vector<MapPointPtr> matches(current_.size(), nullptr);
  int n = 0;
  for (const KeyFramePtr& k : keyframes) n += matcher.search_exhaustive(*k, current_, matches);
  info.matches = std::max(info.matches, n);
  std::fill(current_.points.begin(), current_.points.end(), nullptr);
  if (n < kMinMatches) return false;
  PnpOptions pnp;
  pnp.min_inliers = kMinInliers;
  pnp.seed = options_.seed ^ (current_.id * 0x9E3779B97F4A7C15ull);
  const PnpPoseResult r = pose_from_matches_by_pnp(current_, matches, kMinMatches, pnp);
  if (!r.pnp_success || r.inliers < kMinInliers) {
    std::fill(current_.points.begin(), current_.points.end(), nullptr);
    return false;
  }
  run_filters(&last_, info);
  // With this pose the keyframes' other points can be found where it puts them.
  const OrbMatcher projection_matcher(0.9, true);
  for (const KeyFramePtr& k : keyframes) {
    std::set<std::uint64_t> found;
    for (const MapPointPtr& p : current_.points)
      if (p) found.insert(p->id);
    projection_matcher.search_by_projection(current_, *k, found, 10.0, kOrbThHigh);
  }
  optimize_current_pose();
  return discard_outliers() >= kMinInliers;
}

bool Tracker::track_with_motion_model(FrameTrackingInfo& info, bool long_gap) {
  const OrbMatcher matcher(0.9, true);
  update_last_frame();
  // Over a long gap the last frame's velocity says nothing of the motion
  // since: the last pose, searched twice as wide.
  current_.set_pose(long_gap ? last_.T_cw() : velocity_ * last_.T_cw());
  const bool mono = options_.mode == SensorMode::kMonocular;
  const double th = (mono ? 15.0 : 7.0) * (long_gap ? 2.0 : 1.0);
  std::fill(current_.points.begin(), current_.points.end(), nullptr);
  int n = matcher.search_by_projection(current_, last_, th, mono);
  if (n < 20) {
    std::fill(current_.points.begin(), current_.points.end(), nullptr);
    n = matcher.search_by_projection(current_, last_, 2 * th, mono);
  }
  if (n < 20) return false;
  info.matches = n;
  run_filters(&last_, info);
  optimize_current_pose();
  return discard_outliers() >= 10;
}

void Tracker::update_local_map() {
  // Keyframes: those observing the current points, then for each one its best
  // new covisible, child and parent (ORB-SLAM), at most 80.
  std::map<std::uint64_t, std::pair<KeyFramePtr, int>> counter;
  for (MapPointPtr& p : current_.points) {
    if (!p) continue;
    if (p->bad()) {
      p = nullptr;
      continue;
    }
    for (const auto& [kf_id, obs] : p->observations()) {
      auto& e = counter[kf_id];
      e.first = obs.keyframe;
      ++e.second;
    }
  }
  if (counter.empty()) return;
  constexpr std::size_t kMaxLocal = 80;
  local_keyframes_.clear();
  KeyFramePtr best;
  int best_count = 0;
  const std::uint64_t fid = current_.id;
  for (const auto& [kf_id, e] : counter) {
    if (e.first->bad()) continue;
    if (e.second > best_count) {
      best_count = e.second;
      best = e.first;
    }
    local_keyframes_.push_back(e.first);
    e.first->track_reference_for_frame = fid;
  }
  auto take = [&](const KeyFramePtr& k) {
    if (!k || k->bad() || k->track_reference_for_frame == fid) return false;
    local_keyframes_.push_back(k);
    k->track_reference_for_frame = fid;
    return true;
  };
  for (std::size_t i = 0; i < local_keyframes_.size() && local_keyframes_.size() < kMaxLocal; ++i) {
    const KeyFramePtr k = local_keyframes_[i];
    for (const KeyFramePtr& n : k->best_covisibles(10))
      if (take(n)) break;
    for (const auto& [child_id, child] : k->children())
      if (take(child)) break;
    take(k->parent());
  }
  if (best) {
    reference_kf_ = best;
    current_.reference = best;
  }
  local_points_.clear();
  for (const KeyFramePtr& k : local_keyframes_) {
    for (const MapPointPtr& p : k->points) {
      if (!p || p->bad() || p->track_reference_for_frame == fid) continue;
      p->track_reference_for_frame = fid;
      local_points_.push_back(p);
    }
  }
}

void Tracker::search_local_points() {
  double th = options_.mode == SensorMode::kRgbd ? 3.0 : 1.0;
  if (relocalized_ && current_.id < last_reloc_frame_id_ + 2) th = 5.0;
  search_local_points_within(th);
}

void Tracker::search_local_points_within(double th) {
  const std::uint64_t fid = current_.id;
  for (MapPointPtr& p : current_.points) {
    if (!p) continue;
    if (p->bad()) {
      p = nullptr;
      continue;
    }
    ++p->visible;
    p->last_seen_frame = fid;
  }
  std::vector<ProjectedPoint> projected;
  for (const MapPointPtr& p : local_points_) {
    if (p->last_seen_frame == fid || p->bad()) continue;
    ProjectedPoint pp;
    if (!project_into_frame(current_, *p, 0.5f, &pp)) continue;
    ++p->visible;
    pp.point = p;
    projected.push_back(pp);
  }
  if (projected.empty()) return;
  const OrbMatcher matcher(0.8);
  matcher.search_by_projection(current_, projected, th);
}

bool Tracker::track_local_map(FrameTrackingInfo& info) {
  update_local_map();
  search_local_points();
  optimize_current_pose();
  matches_inliers_ = 0;
  for (std::size_t i = 0; i < current_.points.size(); ++i) {
    MapPointPtr& p = current_.points[i];
    if (!p) continue;
    if (!current_.outliers[i]) {
      ++p->found;
      if (p->num_observations() > 0) ++matches_inliers_;
    } else if (options_.mode == SensorMode::kStereo) {
      p = nullptr;
    }
  }
  info.inliers = matches_inliers_;
  peak_inliers_since_keyframe_ = std::max(peak_inliers_since_keyframe_, matches_inliers_);
  if (relocalized_ &&
      current_.id < last_reloc_frame_id_ + static_cast<std::uint64_t>(options_.max_frames_between_keyframes) &&
      matches_inliers_ < 50)
    return false;
  return matches_inliers_ >= 30;
}

double Tracker::view_shift_px() const {
  std::vector<double> shift;
  for (std::size_t i = 0; i < current_.size(); ++i) {
    const MapPointPtr& p = current_.points[i];
    if (!p || current_.outliers[i] || p->bad()) continue;
    const int j = p->index_in(reference_kf_->id);
    if (j < 0) continue;
    const cv::Point2f d =
        current_.features.keys_un[i].pt - reference_kf_->features.keys_un[static_cast<std::size_t>(j)].pt;
    shift.push_back(std::hypot(d.x, d.y));
  }
  if (shift.empty()) return std::numeric_limits<double>::infinity();
  const auto mid = shift.begin() + static_cast<std::ptrdiff_t>(shift.size() / 2);
  std::nth_element(shift.begin(), mid, shift.end());
  return *mid;
}

bool Tracker::need_new_keyframe() const {
  const auto max_frames = static_cast<std::uint64_t>(options_.max_frames_between_keyframes);
  const auto min_frames = static_cast<std::uint64_t>(options_.min_frames_between_keyframes);
  const std::size_t n_kfs = map_.num_keyframes_in(map_.active_map());
  if (relocalized_ && current_.id < last_reloc_frame_id_ + max_frames && n_kfs > max_frames) return false;
  if (!reference_kf_) return false;
  const int min_obs = n_kfs <= 2 ? 2 : 3;
  const int ref_matches = reference_kf_->tracked_points(min_obs);
  const bool idle = mapper_.accepts_keyframes();
  const bool mono = options_.mode == SensorMode::kMonocular;
  int tracked_close = 0, untracked_close = 0;
  if (!mono) {
    const double th_depth = current_.camera->th_depth;
    for (std::size_t i = 0; i < current_.size(); ++i) {
      const float z = current_.features.depth[i];
      if (z <= 0 || z >= th_depth || current_.features.rejected[i]) continue;
      if (current_.points[i] && !current_.outliers[i])
        ++tracked_close;
      else
        ++untracked_close;
    }
  }
  const bool need_close = tracked_close < 100 && untracked_close > 70;
  double th_ref_ratio = mono ? 0.9 : 0.75;
  if (n_kfs < 2) th_ref_ratio = 0.4;
  const bool c1a = current_.id >= last_kf_frame_id_ + max_frames;
  const bool c1b = current_.id >= last_kf_frame_id_ + min_frames && idle;
  const bool c1c = !mono && (matches_inliers_ < ref_matches * 0.25 || need_close);
  bool fewer = matches_inliers_ < ref_matches * th_ref_ratio;
  if (fewer && n_kfs >= 2 && !c1a && options_.keyframe_min_shift_px > 0) {
    // With depth every feature of a keyframe becomes a point, unrepeatable
    // corners too, so what the reference "holds" is the best tracking since it.
    const int held = mono ? ref_matches : peak_inliers_since_keyframe_;
    if (matches_inliers_ >= held * options_.keyframe_lost_ratio)
      fewer = view_shift_px() >= options_.keyframe_min_shift_px;
  }
  const bool c2 = (fewer || need_close) && matches_inliers_ > 15;
  if (!((c1a || c1b || c1c) && c2)) return false;
  if (idle) return true;
  return !mono && mapper_.queue_size() < 3;
}

namespace {

// The depth at which a frame sees the map's points, per square cell of the image.
class SurfaceDepthGrid {
 public:
  static constexpr int kCellPx = 40;
  static constexpr std::size_t kMinPoints = 3;
  SurfaceDepthGrid(const SlamFrame& frame, const std::vector<MapPointPtr>& points) {
    const SlamCamera& cam = *frame.camera;
    cols_ = static_cast<int>(std::ceil(cam.max_x / kCellPx)) + 1;
    rows_ = static_cast<int>(std::ceil(cam.max_y / kCellPx)) + 1;
    std::vector<std::vector<float>> cells(static_cast<std::size_t>(cols_ * rows_));
    for (const MapPointPtr& p : points) {
      if (!p || p->bad()) continue;
      const Eigen::Vector3d Xc = frame.T_cw() * p->position_at(frame.timestamp);
      if (Xc.z() <= 0) continue;
      const double u = cam.fx * Xc.x() / Xc.z() + cam.cx, v = cam.fy * Xc.y() / Xc.z() + cam.cy;
      if (!cam.in_image(u, v) || u < 0 || v < 0) continue;
      cells[index(static_cast<float>(u), static_cast<float>(v))].push_back(static_cast<float>(Xc.z()));
    }
    median_.assign(cells.size(), 0.0f);
    for (std::size_t c = 0; c < cells.size(); ++c) {
      std::vector<float>& d = cells[c];
      if (d.size() < kMinPoints) continue;
      std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
      median_[c] = d[d.size() / 2];
    }
  }
  /// The median depth of the map's points in the cell of (u, v); 0 when too few.
  float at(float u, float v) const {
    if (u < 0 || v < 0) return 0.0f;
    const std::size_t i = index(u, v);
    return i < median_.size() ? median_[i] : 0.0f;
  }

 private:
  std::size_t index(float u, float v) const {
    const int c = std::min(cols_ - 1, static_cast<int>(u) / kCellPx),
              r = std::min(rows_ - 1, static_cast<int>(v) / kCellPx);
    return static_cast<std::size_t>(r * cols_ + c);
  }
  int cols_ = 1, rows_ = 1;
  std::vector<float> median_;
};

}  // namespace

void Tracker::mark_occluders() {
  if (options_.mode == SensorMode::kMonocular || !(options_.occluder_depth_ratio > 0)) return;
  const SurfaceDepthGrid surface(current_, local_points_);
  int unmatched = 0;
  for (std::size_t i = 0; i < current_.size(); ++i) {
    const float z = current_.features.depth[i];
    if (z <= 0 || current_.features.rejected[i]) continue;
    const cv::Point2f& px = current_.features.keys_un[i].pt;
    const float behind = surface.at(px.x, px.y);
    if (!(behind > 0 && z < options_.occluder_depth_ratio * behind)) continue;
    current_.features.rejected[i] = 1;
    ++occluder_features_;
    if (current_.points[i]) {
      current_.points[i] = nullptr;  // a point of the surface behind cannot be seen through it
      ++unmatched;
    }
  }
  if (unmatched > 0) {
    optimize_current_pose();
    matches_inliers_ = 0;
    for (std::size_t i = 0; i < current_.points.size(); ++i)
      if (current_.points[i] && !current_.outliers[i]) ++matches_inliers_;
  }
}

KeyFramePtr Tracker::create_new_keyframe(const std::optional<Eigen::Isometry3d>& kinematics) {
  auto kf = std::make_shared<KeyFrame>(map_.new_keyframe_id(), current_);
  kf->map_id = map_.active_map();  // local mapping inserts it later, perhaps after a switch of map
  kf->features.compute_bow(vocabulary_);
  if (kinematics) {
    kf->has_kinematics = true;
    kf->kinematic_T_world_camera = *kinematics;
  }
  // Outliers are not observations of the keyframe.
  for (std::size_t i = 0; i < kf->points.size(); ++i)
    if (current_.outliers[i]) kf->points[i] = nullptr;
  reference_kf_ = kf;
  current_.reference = kf;
  if (options_.mode != SensorMode::kMonocular) {
    // New points from close features with depth (nearest first), at least 100.
    std::vector<std::pair<float, std::size_t>> by_depth;
    for (std::size_t i = 0; i < current_.size(); ++i) {
      const float z = current_.features.depth[i];
      if (z > 0 && !current_.features.rejected[i]) by_depth.emplace_back(z, i);
    }
    std::sort(by_depth.begin(), by_depth.end());
    // With a breathing model a new point takes its neighbourhood's motion, and
    // the depth measures it where it is now: its rest position is that minus
    // its displacement now (as local mapping's triangulation does).
    const MotionFieldPtr field = map_.motion_field();
    int n = 0;
    for (const auto& [z, i] : by_depth) {
      const MapPointPtr& existing = kf->points[i];
      if (!existing || existing->num_observations() < 1) {
        Eigen::Vector3d X;
        if (!current_.unproject(static_cast<int>(i), &X)) continue;
        const PointMotionPtr motion = field ? field->interpolate(X) : nullptr;
        if (motion) X -= motion->offset(current_.timestamp);
        auto p = std::make_shared<MapPoint>(map_.new_point_id(), X, kf, current_.id);
        p->motion = motion;
        p->colour = kf->features.colour_at(static_cast<int>(i));
        kf->points[i] = nullptr;
        map_.add_observation(p, kf, static_cast<int>(i));
        p->update_descriptor();
        p->update_normal_and_depth(*kf->pyramid);
        map_.add_point(p);
        current_.points[i] = p;
      }
      ++n;
      if (z > current_.camera->th_depth && n > 100) break;
    }
  }
  last_kf_ = kf;
  last_kf_frame_id_ = current_.id;
  peak_inliers_since_keyframe_ = 0;
  return kf;
}

// --- dynamic-feature filters ----------------------------------------------------------

void Tracker::match_unassigned_to_previous(const SlamFrame& previous, std::vector<bool>& has,
                                           std::vector<Eigen::Vector2d>& px) const {
  const FeatureSet& cur = current_.features;
  const FeatureSet& prev = previous.features;
  const ScalePyramid& pyr = *current_.pyramid;
  std::vector<int> claimed(prev.size(), -1);
  std::vector<int> claim_distance(prev.size(), std::numeric_limits<int>::max());
  std::vector<int> candidates;
  if (cur.descriptors.cols != 32 || prev.descriptors.cols != 32 || cur.descriptors.type() != CV_8UC1 ||
      prev.descriptors.type() != CV_8UC1)
    return;  // not ORB descriptors: no matches rather than reads past a row
  for (std::size_t i = 0; i < cur.size(); ++i) {
    if (has[i]) continue;
    const cv::KeyPoint& k = cur.keys_un[i];
    const float radius = 15.0f * pyr.scale[static_cast<std::size_t>(k.octave)];
    prev.grid.in_area(k.pt.x, k.pt.y, radius, k.octave - 1, k.octave + 1, candidates);
    const std::uint8_t* di = cur.descriptors.ptr<std::uint8_t>(static_cast<int>(i));
    int best = std::numeric_limits<int>::max(), best2 = best, best_idx = -1;
    for (int j : candidates) {
      const int d = hamming_256(di, prev.descriptors.ptr<std::uint8_t>(j));
      if (d < best) {
        best2 = best;
        best = d;
        best_idx = j;
      } else if (d < best2) {
        best2 = d;
      }
    }
    if (best_idx < 0 || best > kOrbThLow || best > 0.8 * best2) continue;
    const auto j = static_cast<std::size_t>(best_idx);
    if (claim_distance[j] <= best) continue;  // a better feature already took it
    if (claimed[j] >= 0) has[static_cast<std::size_t>(claimed[j])] = false;
    claimed[j] = static_cast<int>(i);
    claim_distance[j] = best;
    has[i] = true;
    px[i] = Eigen::Vector2d(prev.keys_un[j].pt.x, prev.keys_un[j].pt.y);
  }
}

void Tracker::run_filters(const SlamFrame* previous, FrameTrackingInfo& info) {
  if (!filters_ || filters_->empty() || filters_ran_) return;
  filters_ran_ = true;
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t n = current_.size();
  FeatureFilterInput in;
  in.frame = source_;
  in.grey = current_.features.grey;
  const SlamCamera& cam = *current_.camera;
  in.camera.width = cam.model.width;
  in.camera.height = cam.model.height;
  in.camera.fx = cam.fx;
  in.camera.fy = cam.fy;
  in.camera.cx = cam.cx;
  in.camera.cy = cam.cy;
  in.image_camera = cam.model;
  in.keypoints = current_.features.keys_un;
  in.has_previous.assign(n, false);
  in.previous_pixel.assign(n, Eigen::Vector2d::Zero());
  in.has_map_point.assign(n, false);
  in.map_point_world.assign(n, Eigen::Vector3d::Zero());
  in.map_point_id.assign(n, 0);
  if (previous && filters_->reads_previous()) {
    in.previous_grey = previous->features.grey;
    // The same map point in the previous frame; then descriptor matches for the rest.
    std::unordered_map<std::uint64_t, std::size_t> index_of;
    for (std::size_t j = 0; j < previous->points.size(); ++j)
      if (previous->points[j]) index_of[previous->points[j]->id] = j;
    for (std::size_t i = 0; i < n; ++i) {
      const MapPointPtr& p = current_.points[i];
      if (!p) continue;
      const auto it = index_of.find(p->id);
      if (it == index_of.end()) continue;
      in.has_previous[i] = true;
      const cv::Point2f& q = previous->features.keys_un[it->second].pt;
      in.previous_pixel[i] = Eigen::Vector2d(q.x, q.y);
    }
    match_unassigned_to_previous(*previous, in.has_previous, in.previous_pixel);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const MapPointPtr& p = current_.points[i];
    if (!p || p->bad()) continue;
    in.has_map_point[i] = true;
    in.map_point_world[i] = p->position_at(current_.timestamp);
    in.map_point_id[i] = p->id;
  }
  if (current_.has_pose() && state_ == TrackingState::kOk) {
    in.has_predicted_pose = true;
    in.T_camera_world_predicted = current_.T_cw();
  }
  if (previous && previous->has_pose()) {
    in.has_previous_pose = true;
    in.T_camera_world_previous = previous->T_cw();
  }
  if (reference_kf_ && !reference_kf_->bad()) {
    std::vector<KeyFramePtr> refs{reference_kf_};
    for (const KeyFramePtr& k : reference_kf_->best_covisibles(4)) refs.push_back(k);
    for (const KeyFramePtr& k : refs) {
      if (k->bad()) continue;
      in.references.push_back({k->features.grey, k->T_cw(), k->timestamp});
    }
  }
  filters_->classify(std::move(in), current_.features.rejected);
  for (std::size_t k = 0; k < filters_->counts().size() && k < info.rejected_by_filter.size(); ++k)
    info.rejected_by_filter[k] = static_cast<int>(filters_->counts()[k].frame);
  for (std::size_t i = 0; i < n; ++i)
    if (current_.features.rejected[i]) current_.points[i] = nullptr;
  info.filter_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// --- kinematic scale ---------------------------------------------------------------------

void Tracker::apply_world_transform(const Sim3& S) {
  const std::uint32_t active = map_.active_map();  // the other maps of the Atlas keep their worlds
  map_.transform(S, active);
  auto move_frame = [&S](SlamFrame& f) {
    if (!f.has_pose()) return;
    Eigen::Isometry3d T_wc = Eigen::Isometry3d::Identity();
    T_wc.linear() = S.R * f.T_wc().linear();
    T_wc.translation() = S * f.center();
    f.set_pose(T_wc.inverse());
  };
  move_frame(current_);
  move_frame(last_);
  // Relative poses keep their rotation; their translations scale.
  velocity_.translation() *= S.s;
  std::set<std::uint64_t> culled_done;
  for (TrajectoryRecord& r : records_) {
    if (!r.tracked || r.map_id != active) continue;
    r.T_c_r.translation() *= S.s;
    for (KeyFramePtr k = r.reference; k && k->bad(); k = k->parent()) {
      if (!culled_done.insert(k->id).second) break;
      k->T_c_parent.translation() *= S.s;
    }
  }
  scale_ *= S.s;
}

void Tracker::refine_kinematic_alignment() {
  std::lock_guard<std::mutex> lock(map_.mutex());
  refine_kinematic_alignment_locked();
}

void Tracker::refine_kinematic_alignment_locked() {
  if (options_.mode != SensorMode::kMonocular || state_ == TrackingState::kNotInitialized) return;
  std::vector<Eigen::Isometry3d> slam, robot;
  // Frames of the active map only (the others of the Atlas, and those of a
  // map dropped by a reset, are in other worlds).
  const std::uint64_t first_frame = map_.origins.empty() ? 0 : map_.origins.back()->frame_id;
  for (const TrajectoryRecord& r : records_) {
    if (!r.has_kinematics || r.frame_id < first_frame || r.map_id != map_.active_map()) continue;
    const auto T_cw = pose_of(r);
    if (!T_cw) continue;
    slam.push_back(T_cw->inverse());
    robot.push_back(r.kinematic_T_world_camera);
  }
  const auto a = align_to_robot(slam, robot, true, kinematic_sigma_);
  if (!a || !(a->scale_relative_std < scale_relative_std_)) return;
  apply_world_transform(a->S);
  scale_relative_std_ = a->scale_relative_std;
}

int Tracker::refine_poses_with_breathing_model() {
  std::lock_guard<std::mutex> lock(map_.mutex());
  if (!breathing_ || !breathing_->model().valid) return 0;
  int refined = 0;
  for (TrajectoryRecord& r : records_) {
    const auto initial = pose_of(r);
    if (!initial || r.matches.empty()) continue;
    std::vector<Eigen::Vector3d> points_w;
    std::vector<Observation> observations;
    for (const TrajectoryRecord::Match& m : r.matches) {
      MapPointPtr p = m.point;
      while (p && p->replaced_by) p = p->replaced_by;  // fused since
      if (!p || p->bad()) continue;
      Observation o;
      o.pixel = m.pixel;
      o.right_u = m.right_u;
      o.inv_sigma2 = m.inv_sigma2;
      points_w.push_back(p->position_at(r.timestamp));
      observations.push_back(o);
    }
    if (observations.size() < 20) continue;
    const PoseOptimizationResult o = optimize_pose(*initial, points_w, observations, current_.camera->intrinsics());
    // Kept only when most matches still agree: a frame whose points were mostly culled keeps its pose.
    if (o.num_inliers < 20 || 2 * o.num_inliers < static_cast<int>(observations.size())) continue;
    r.refined_T_cw = o.T_camera_world;
    ++refined;
  }
  breathing_refined_frames_ = refined;
  return refined;
}

void Tracker::start_in_loaded_map() {
  for (const KeyFramePtr& o : map_.origins)
    if (o->has_kinematics) robot_world_maps_.insert(o->map_id);
  state_ = TrackingState::kLost;
  has_last_ = false;
  has_velocity_ = false;
  scale_ = initial_scale_ = 1.0;
  options_.kinematic_refinement = false;
}

void Tracker::reset() {
  mapper_.reset();
  std::lock_guard<std::mutex> lock(map_.mutex());
  const std::uint32_t active = map_.active_map();
  // Without kinematics a new map has a new, unrelated world frame: the frames
  // tracked in the dropped one cannot be expressed in it (ORB-SLAM drops them too).
  if (!map_in_robot_world(active))
    for (TrajectoryRecord& r : records_)
      if (r.map_id == active) r.tracked = false;
  if (map_.map_ids().size() > 1)
    map_.erase_map(active);  // the other maps of the Atlas stay
  else
    map_.clear();
  forget_active_map_state();
}

void Tracker::start_new_map() {
  std::lock_guard<std::mutex> lock(map_.mutex());
  map_scales_[map_.active_map()] = {scale_, initial_scale_, scale_relative_std_};
  map_.start_new_map();
  forget_active_map_state();
}

bool Tracker::relocalize_current(const std::optional<Eigen::Isometry3d>& kinematics) {
  if (!relocalizer_) return false;
  if (!relocalizer_->relocalize(current_, map_) && !(kinematics && relocalize_from_arm(*kinematics))) return false;
  relocalized_ = true;
  last_reloc_frame_id_ = current_.id;
  // Into whichever map of the Atlas the view was found in.
  if (current_.reference && current_.reference->map_id != map_.active_map()) {
    switch_to_map(current_.reference->map_id);
    reference_kf_ = current_.reference;
  }
  return true;
}

bool Tracker::relocalize_from_arm(const Eigen::Isometry3d& T_world_camera) {
  const std::uint32_t active = map_.active_map();
  if (!map_in_robot_world(active)) return false;
  // The active map's keyframes nearest the arm's camera and looking its way.
  const Eigen::Vector3d centre = T_world_camera.translation(), axis = T_world_camera.linear().col(2);
  std::vector<std::pair<double, KeyFramePtr>> near;
  for (const KeyFramePtr& kf : map_.keyframes_in(active))
    if (!kf->bad() && kf->T_wc().linear().col(2).dot(axis) > std::cos(kArmPriorMaxAngleRad))
      near.emplace_back((kf->center() - centre).norm(), kf);
  if (near.empty()) return false;
  std::sort(near.begin(), near.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first < b.first : a.second->id < b.second->id;
  });
  near.resize(std::min<std::size_t>(near.size(), kArmPriorKeyframes));
  local_keyframes_.clear();
  local_points_.clear();
  std::set<std::uint64_t> seen;
  for (const auto& [distance, kf] : near) {
    local_keyframes_.push_back(kf);
    for (const MapPointPtr& p : kf->live_points())
      if (seen.insert(p->id).second) local_points_.push_back(p);
  }
  // Where the measured pose puts those points, a wide search, then the usual
  // narrow one from the pose it gave (the arm is off by its noise and bias).
  current_.set_pose(T_world_camera.inverse());
  std::fill(current_.points.begin(), current_.points.end(), nullptr);
  current_.outliers.assign(current_.size(), false);
  for (const double th : {5.0, 1.0}) {
    search_local_points_within(th);
    optimize_current_pose();
    if (discard_outliers() < kBackfillMinInliers) {
      std::fill(current_.points.begin(), current_.points.end(), nullptr);
      return false;
    }
  }
  current_.reference = near.front().second;
  ++arm_relocalizations_;
  return true;
}

void Tracker::switch_to_map(std::uint32_t map_id) {
  map_.set_active_map(map_id);
  if (const auto it = map_scales_.find(map_id); it != map_scales_.end()) {
    scale_ = it->second.scale;
    initial_scale_ = it->second.initial_scale;
    scale_relative_std_ = it->second.relative_std;
  }
}

void Tracker::forget_active_map_state() {
  state_ = TrackingState::kNotInitialized;
  init_.reset();
  has_last_ = false;
  has_velocity_ = false;
  reference_kf_.reset();
  last_kf_.reset();
  local_keyframes_.clear();
  local_points_.clear();
  relocalized_ = false;
  scale_relative_std_ = 0.0;
  before_map_.clear();
}

}  // namespace mspipe::slam
