#include "slam_system.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "mspipe/statistics.hpp"

namespace mspipe::slam {

std::string SlamOptions::validate() const {
  if (std::string e = extractor.validate(); !e.empty()) return "extractor: " + e;
  if (std::string e = stereo.validate(); !e.empty()) return "stereo: " + e;
  if (std::string e = tracking.validate(); !e.empty()) return "tracking: " + e;
  if (std::string e = mapping.validate(); !e.empty()) return "mapping: " + e;
  if (std::string e = filters.validate(); !e.empty()) return "filters: " + e;
  if (std::string e = relocalizer.validate(); !e.empty()) return "relocalizer: " + e;
  std::ostringstream why;
  if (init_num_features < 0)
    why << "init_num_features = " << init_num_features << " must be >= 0";
  else if (!(rgbd_baseline_m > 0))
    why << "rgbd_baseline_m = " << rgbd_baseline_m << " must be > 0";
  else if (!(close_depth_baselines > 0))
    why << "close_depth_baselines = " << close_depth_baselines << " must be > 0";
  return why.str();
}

namespace {

std::string type_name(int type) {
  switch (type) {
    case CV_8UC1:
      return "CV_8UC1";
    case CV_8UC3:
      return "CV_8UC3";
    case CV_8UC4:
      return "CV_8UC4";
    case CV_16UC1:
      return "CV_16UC1";
    case CV_32FC1:
      return "CV_32FC1";
    default:
      return "type " + std::to_string(type);
  }
}

std::string size_text(const cv::Mat& m) { return std::to_string(m.cols) + "x" + std::to_string(m.rows); }

cv::Mat to_grey(const cv::Mat& image) {
  if (image.type() == CV_8UC1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, image.type() == CV_8UC4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return grey;
}

bool same_intrinsics(const CameraModel& a, const CameraModel& b) {
  auto close = [](double x, double y) { return std::fabs(x - y) <= 1e-6 * std::max(1.0, std::fabs(x)); };
  return a.width == b.width && a.height == b.height && close(a.fx, b.fx) && close(a.fy, b.fy) && close(a.cx, b.cx) &&
         close(a.cy, b.cy) && a.distortion_model == b.distortion_model && a.distortion == b.distortion;
}

}  // namespace

SlamSystem::SlamSystem(const SlamOptions& options, std::shared_ptr<const BowVocabulary> vocabulary)
    : options_(options), vocabulary_(std::move(vocabulary)) {
  if (const std::string e = options_.validate(); !e.empty()) throw std::invalid_argument(e);
  if (!vocabulary_ || vocabulary_->empty()) throw std::invalid_argument("the SLAM needs a non-empty vocabulary");
  extractor_ = std::make_unique<OrbExtractor>(options_.extractor);
  const int init_features = options_.init_num_features > 0            ? options_.init_num_features
                            : options_.mode == SensorMode::kMonocular ? 2 * options_.extractor.num_features
                                                                      : 0;
  if (init_features > 0 && init_features != options_.extractor.num_features) {
    OrbExtractorOptions init = options_.extractor;
    init.num_features = init_features;
    init_extractor_ = std::make_unique<OrbExtractor>(init);
  }
  pyramid_ = std::make_shared<const ScalePyramid>(
      ScalePyramid::make(options_.extractor.num_levels, options_.extractor.scale_factor));
  filters_ = std::make_unique<FeatureFilterStack>(options_.filters);
  map_ = std::make_unique<Map>();
  LocalMappingOptions mapping = options_.mapping;
  mapping.monocular = options_.mode == SensorMode::kMonocular;
  mapping.threaded = options_.mapping_thread;
  mapper_ = std::make_unique<LocalMapper>(*map_, *vocabulary_, mapping);
  TrackingOptions tracking = options_.tracking;
  tracking.mode = options_.mode;
  tracker_ = std::make_unique<Tracker>(*map_, *vocabulary_, *mapper_, filters_.get(), tracking);
  if (options_.relocalization) {
    relocalizer_ = std::make_unique<BowRelocalizer>(*vocabulary_, options_.relocalizer);
    tracker_->set_relocalizer(relocalizer_.get());
  }
  if (options_.loop_closing) {
    LoopClosingOptions loops;
    loops.threaded = options_.mapping_thread;
    loops.fix_scale = options_.mode != SensorMode::kMonocular;
    loops.seed = options_.tracking.seed;
    closer_ = std::make_unique<LoopCloser>(*vocabulary_, loops);
    mapper_->set_keyframe_consumer(closer_.get());
  }
}

SlamSystem::~SlamSystem() {
  if (mapper_) mapper_->finish();
  if (closer_) closer_->finish();
}

void SlamSystem::check_frame(const Frame& frame) const {
  const std::string where =
      "frame " + std::to_string(frame.index) + (frame.source.empty() ? "" : " (" + frame.source + ")");
  const cv::Mat& img = frame.image;
  if (img.empty()) throw InputError(where + ": no image");
  if (img.type() != CV_8UC1 && img.type() != CV_8UC3 && img.type() != CV_8UC4)
    throw InputError(where + ": image is " + type_name(img.type()) + ", the SLAM needs 8-bit grey or BGR");
  if (!frame.camera.valid())
    throw InputError(where + ": missing or invalid camera model (size " + std::to_string(frame.camera.width) + "x" +
                     std::to_string(frame.camera.height) + ", fx " + std::to_string(frame.camera.fx) + ", fy " +
                     std::to_string(frame.camera.fy) + "): give the source intrinsics or a calibration");
  if (img.cols != frame.camera.width || img.rows != frame.camera.height)
    throw InputError(where + ": image is " + size_text(img) + " but its camera model is " +
                     std::to_string(frame.camera.width) + "x" + std::to_string(frame.camera.height));
  if (camera_ && !same_intrinsics(camera_->model, frame.camera))
    throw InputError(where + ": the camera model differs from the first frame's (one camera per run)");
  if (!frame.mask.empty() && (frame.mask.type() != CV_8UC1 || frame.mask.size() != img.size()))
    throw InputError(where + ": mask must be CV_8UC1 of the image's size, got " + type_name(frame.mask.type()) + " " +
                     size_text(frame.mask));
  if (options_.mode == SensorMode::kStereo) {
    if (frame.right.empty()) throw InputError(where + ": stereo mode needs a right image");
    if (frame.right.size() != img.size())
      throw InputError(where + ": stereo pair of different sizes: left " + size_text(img) + ", right " +
                       size_text(frame.right));
    if (frame.right.type() != CV_8UC1 && frame.right.type() != CV_8UC3 && frame.right.type() != CV_8UC4)
      throw InputError(where + ": right image is " + type_name(frame.right.type()) + ", needs 8-bit grey or BGR");
  }
  if (options_.mode == SensorMode::kRgbd) {
    if (frame.depth.empty()) throw InputError(where + ": rgbd mode needs a depth image");
    if (frame.depth.type() != CV_32FC1)
      throw InputError(where + ": depth is " + type_name(frame.depth.type()) + ", needs CV_32FC1 metres");
    if (frame.depth.size() != img.size())
      throw InputError(where + ": depth " + size_text(frame.depth) + " is not registered to the " + size_text(img) +
                       " image");
  }
}

void SlamSystem::set_up_camera(const Frame& frame) {
  double baseline = 0.0;
  if (options_.mode == SensorMode::kStereo) {
    const Eigen::Isometry3d& T = frame.T_left_right;
    const double angle = Eigen::AngleAxisd(T.linear()).angle();
    const Eigen::Vector3d t = T.translation();
    const bool rectified = angle < 1e-3 && std::fabs(t.y()) <= 1e-3 * std::fabs(t.x()) + 1e-9 &&
                           std::fabs(t.z()) <= 1e-3 * std::fabs(t.x()) + 1e-9 && t.x() > 0;
    CameraModel right = frame.camera_right;
    const bool same = right.valid() && std::fabs(right.fx - frame.camera.fx) < 1e-6 &&
                      std::fabs(right.fy - frame.camera.fy) < 1e-6 && std::fabs(right.cy - frame.camera.cy) < 1e-6 &&
                      std::fabs(right.cx - frame.camera.cx) < 1e-6;
    const auto distorted = [](const CameraModel& m) {
      return m.distortion_model != CameraModel::Distortion::kNone &&
             std::any_of(m.distortion.begin(), m.distortion.end(), [](double d) { return d != 0.0; });
    };
    if (!rectified || !same || distorted(frame.camera) || distorted(right)) {
      std::ostringstream why;
      why << "frame " << frame.index
          << ": stereo mode needs a rectified pair (undistorted, same intrinsics, right camera at +x of the left "
             "with no rotation); got rotation "
          << angle * 180 / M_PI << " deg, translation (" << t.x() << ", " << t.y() << ", " << t.z()
          << ") m: set the source's undistort: true (or a calibration)";
      throw InputError(why.str());
    }
    baseline = t.x();
  } else if (options_.mode == SensorMode::kRgbd) {
    baseline = options_.rgbd_baseline_m;
  }
  try {
    camera_ =
        std::make_shared<const SlamCamera>(make_slam_camera(frame.camera, baseline, options_.close_depth_baselines));
  } catch (const std::invalid_argument& e) {
    throw InputError("frame " + std::to_string(frame.index) + ": " + e.what());
  }
}

LoadedMap SlamSystem::load_map(const std::string& path, bool keep_motions) {
  if (next_index_ > 0) throw std::logic_error("SlamSystem::load_map after the first frame");
  MapLoadExpectations expect;
  expect.mode = options_.mode;
  expect.pyramid_levels = options_.extractor.num_levels;
  expect.pyramid_factor = options_.extractor.scale_factor;
  if (options_.mode == SensorMode::kRgbd) expect.baseline_m = options_.rgbd_baseline_m;
  loaded_ = slam::load_map(path, *map_, *vocabulary_, expect);
  if (!keep_motions) {
    std::lock_guard<std::mutex> lock(map_->mutex());
    for (const MapPointPtr& p : map_->points()) p->motion = nullptr;
    map_->set_motion(nullptr, {}, {});
  }
  tracker_->start_in_loaded_map();
  return *loaded_;
}

FrameResult SlamSystem::process(const Frame& frame, const CameraPose* kinematics) {
  if (finished_) throw std::logic_error("SlamSystem::process after finish()");
  const auto t0 = std::chrono::steady_clock::now();
  check_frame(frame);
  if (!camera_) {
    set_up_camera(frame);
    if (loaded_) {
      // New frames share the loaded keyframes' camera, which must be this one.
      const CameraModel& m = loaded_->header.camera;
      const CameraModel& c = frame.camera;
      const bool same = m.width == c.width && m.height == c.height && std::fabs(m.fx - c.fx) < 1e-6 &&
                        std::fabs(m.fy - c.fy) < 1e-6 && std::fabs(m.cx - c.cx) < 1e-6 && std::fabs(m.cy - c.cy) < 1e-6;
      if (!same) {
        std::ostringstream why;
        why << "frame " << frame.index << ": camera " << c.width << "x" << c.height << " fx " << c.fx << " fy " << c.fy
            << " cx " << c.cx << " cy " << c.cy << " is not the loaded map's (" << m.width << "x" << m.height << " fx "
            << m.fx << " fy " << m.fy << " cx " << m.cx << " cy " << m.cy << ")";
        throw InputError(why.str());
      }
      camera_ = loaded_->camera;
    }
  }
  FrameImages images;
  images.grey = to_grey(frame.image);
  if (frame.image.type() == CV_8UC3) images.colour = frame.image;
  if (options_.mode == SensorMode::kStereo) images.right = to_grey(frame.right);
  if (options_.mode == SensorMode::kRgbd) images.depth = frame.depth;
  images.mask = frame.mask;
  if (!frame.labels.empty()) {
    if (frame.labels.size() != frame.image.size() ||
        (frame.labels.type() != CV_8UC1 && frame.labels.type() != CV_16UC1)) {
      std::ostringstream why;
      why << "frame " << frame.index << ": labels " << frame.labels.cols << "x" << frame.labels.rows << " (type "
          << frame.labels.type() << ") must be CV_8UC1 or CV_16UC1 of the image's size " << frame.image.cols << "x"
          << frame.image.rows;
      throw InputError(why.str());
    }
    images.labels = frame.labels;
  }
  const bool initializing = tracker_->state() == TrackingState::kNotInitialized;
  const OrbExtractor& extractor = initializing && init_extractor_ ? *init_extractor_ : *extractor_;
  SlamFrame sf =
      make_slam_frame(next_index_, frame.timestamp, images, camera_, pyramid_, extractor, &extractor, &options_.stereo);
  ++next_index_;

  std::optional<Eigen::Isometry3d> kin;
  double sigma = 0.0;
  if (kinematics) {
    kin = kinematics->T_world_camera;
    const double var = kinematics->covariance.diagonal().tail<3>().mean();
    if (var > 0) sigma = std::sqrt(var);
    const double rotation_var = kinematics->covariance.diagonal().head<3>().mean();
    tracker_->set_kinematic_rotation_sigma(rotation_var > 0 ? std::sqrt(rotation_var) : 0.0);
  }
  const FrameTrackingInfo info = tracker_->track(std::move(sf), kin, sigma, &frame);

  FrameResult r;
  r.index = info.frame_id;
  r.timestamp = info.timestamp;
  r.state = info.state;
  r.valid = info.has_pose;
  if (r.valid) r.T_world_camera = info.T_cw.inverse();
  r.features = info.features;
  r.matches = info.matches;
  r.inliers = info.inliers;
  r.rejected_mask = info.rejected_mask;
  r.rejected_by_filter = info.rejected_by_filter;
  r.keyframe = info.keyframe;
  r.initialized_here = info.initialized_here;
  r.mapping_ms = info.mapping_ms;
  r.filter_ms = info.filter_ms;
  r.time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() - info.mapping_ms;
  results_.push_back(r);
  return r;
}

void SlamSystem::finish() {
  if (finished_) return;
  finished_ = true;
  mapper_->finish();
  if (options_.mode == SensorMode::kMonocular && options_.tracking.kinematic_refinement)
    tracker_->refine_kinematic_alignment();
  tracker_->refine_poses_with_breathing_model();
  if (closer_) closer_->finish();
}

std::vector<TumRow> SlamSystem::frame_poses() const {
  std::lock_guard<std::mutex> lock(map_->mutex());
  std::vector<TumRow> out;
  out.reserve(tracker_->records().size());
  const std::set<std::uint32_t> world = tracker_->final_world();
  for (const TrajectoryRecord& r : tracker_->records()) {
    std::optional<Eigen::Isometry3d> T_wc;
    if (world.count(r.map_id) > 0)
      if (const auto T_cw = tracker_->pose_of(r)) T_wc = T_cw->inverse();
    out.push_back({r.timestamp, T_wc});
  }
  return out;
}

Trajectory SlamSystem::trajectory() const {
  Trajectory t;
  for (const auto& [timestamp, pose] : frame_poses())
    if (pose) t.poses.push_back({timestamp, *pose});
  return t;
}

Trajectory SlamSystem::keyframe_trajectory() const {
  std::lock_guard<std::mutex> lock(map_->mutex());
  Trajectory t;
  t.keyframes_only = true;
  const std::set<std::uint32_t> world = tracker_->final_world();
  for (const KeyFramePtr& kf : map_->keyframes())
    if (world.count(kf->map_id) > 0) t.poses.push_back({kf->timestamp, kf->T_wc()});
  std::stable_sort(t.poses.begin(), t.poses.end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.timestamp < b.timestamp; });
  return t;
}

std::vector<ExportedPoint> SlamSystem::map_points() const {
  std::lock_guard<std::mutex> lock(map_->mutex());
  std::vector<ExportedPoint> out;
  const std::set<std::uint32_t> world = tracker_->final_world();
  for (const MapPointPtr& p : map_->points()) {
    if (p->bad() || world.count(p->map_id) == 0) continue;
    out.push_back({p->id, p->position, p->normal, p->colour, static_cast<int>(p->observations().size()), p->label()});
  }
  return out;
}

std::size_t SlamSystem::num_keyframes() const {
  std::lock_guard<std::mutex> lock(map_->mutex());
  return map_->num_keyframes();
}

std::size_t SlamSystem::num_points() const {
  std::lock_guard<std::mutex> lock(map_->mutex());
  return map_->num_points();
}

double SlamSystem::scale() const {
  std::lock_guard<std::mutex> lock(map_->mutex());
  return tracker_->scale();
}

double SlamSystem::initial_scale() const {
  std::lock_guard<std::mutex> lock(map_->mutex());
  return tracker_->initial_scale();
}

int SlamSystem::initializations() const {
  std::lock_guard<std::mutex> lock(map_->mutex());
  return tracker_->initializations();
}

LocalMappingStats SlamSystem::mapping_stats() const { return mapper_->stats(); }

double SlamStatistics::tracked_fraction() const {
  const std::size_t after = frames - frames_before_initialization;
  return after > 0 ? static_cast<double>(tracked_after_initialization) / static_cast<double>(after) : 0.0;
}

double SlamStatistics::tracked_fraction_all() const {
  return frames > 0 ? static_cast<double>(tracked_frames) / static_cast<double>(frames) : 0.0;
}

SlamStatistics SlamSystem::statistics() const {
  SlamStatistics s;
  s.frames = results_.size();
  const std::vector<std::string>& names = filters_->names();
  for (const std::string& name : names) s.rejected.emplace_back(name, 0);
  std::size_t after_init = 0;
  for (const FrameResult& r : results_) {
    s.track_ms.push_back(r.time_ms);
    s.filter_ms.push_back(r.filter_ms);
    s.initialized = s.initialized || r.initialized_here;
    if (s.initialized) {
      ++after_init;
      if (r.valid) ++s.tracked_after_initialization;
    }
    if (r.valid) ++s.tracked_frames;
    if (r.state == TrackingState::kLost) ++s.lost_frames;
    s.rejected_mask += r.rejected_mask;
    for (std::size_t k = 0; k < r.rejected_by_filter.size() && k < s.rejected.size(); ++k)
      s.rejected[k].second += r.rejected_by_filter[k];
  }
  s.frames_before_initialization = s.frames - after_init;
  s.keyframes = num_keyframes();
  s.map_points = num_points();
  s.scale = scale();
  s.initial_scale = initial_scale();
  s.initializations = initializations();
  {
    std::lock_guard<std::mutex> lock(map_->mutex());
    s.maps_created = map_->maps_created();
    s.maps_merged = map_->merges().size();
    s.maps = map_->map_ids().size();
    s.occluder_features = tracker_->occluder_features();
    s.arm_relocalizations = tracker_->arm_relocalizations();
  }
  s.filter_overruled_initializations = tracker_->filter_overruled_initializations();
  s.backfilled_frames = tracker_->backfilled_frames();
  for (const auto& row : frame_poses())
    if (row.T_world_camera) ++s.posed_frames;
  s.mapping = mapping_stats();
  if (relocalizer_) s.relocalization = relocalizer_->stats();
  if (closer_) s.loop_closing = closer_->stats();
  if (!filters_->empty()) {
    s.filter_counts = filters_->counts();
    s.filtered_frames = filters_->frames();
    s.filter_semantic_only_frames = filters_->semantic_only_frames();
    s.filter_overruled_frames = filters_->overruled_frames();
    s.filter_kept_by_degradation = filters_->kept_by_degradation();
  }
  std::lock_guard<std::mutex> lock(map_->mutex());
  if (const BreathingCompensator* b = tracker_->breathing())
    s.breathing = SlamStatistics::Breathing{b->report(), b->model(), tracker_->breathing_refined_frames()};
  return s;
}

std::vector<std::pair<std::string, double>> SlamStatistics::metrics() const {
  std::vector<std::pair<std::string, double>> m;
  auto add = [&m](std::string name, double value) { m.emplace_back(std::move(name), value); };
  if (!track_ms.empty()) {
    add("track_ms_median", percentile(track_ms, 0.5));
    add("track_ms_p95", percentile(track_ms, 0.95));
  }
  if (!rejected.empty() && !filter_ms.empty()) {
    add("filter_ms_median", percentile(filter_ms, 0.5));
    add("filter_ms_p95", percentile(filter_ms, 0.95));
  }
  add("frames", static_cast<double>(frames));
  add("lost_frames", static_cast<double>(lost_frames));
  add("tracked_fraction", tracked_fraction());
  add("frames_before_initialization", static_cast<double>(frames_before_initialization));
  add("tracked_fraction_all", tracked_fraction_all());
  add("posed_fraction", frames > 0 ? static_cast<double>(posed_frames) / static_cast<double>(frames) : 0.0);
  add("backfilled_frames", static_cast<double>(backfilled_frames));
  add("keyframes", static_cast<double>(keyframes));
  add("map_points", static_cast<double>(map_points));
  add("scale", scale);
  add("scale_initial", initial_scale);
  add("initializations", static_cast<double>(initializations));
  add("maps_created", static_cast<double>(maps_created));
  add("maps_merged", static_cast<double>(maps_merged));
  add("maps", static_cast<double>(maps));
  add("occluder_features", static_cast<double>(occluder_features));
  add("local_ba_runs", static_cast<double>(mapping.local_ba_runs));
  add("local_ba_ms_mean",
      mapping.local_ba_runs > 0 ? mapping.local_ba_ms_total / static_cast<double>(mapping.local_ba_runs) : 0);
  add("keyframes_created", static_cast<double>(mapping.keyframes));
  add("keyframes_culled", static_cast<double>(mapping.keyframes_culled));
  add("rejected_mask", static_cast<double>(rejected_mask));
  for (const auto& [name, n] : rejected) add("rejected." + name, static_cast<double>(n));
  for (const FilterCount& c : filter_counts)
    if (filtered_frames > 0) add("filter_ms_mean." + c.name, c.ms / static_cast<double>(filtered_frames));
  if (!rejected.empty()) {
    // Frames whose verdict would have removed most features or the pose's support (filter_stack.hpp).
    add("filter_degraded_frames", static_cast<double>(filter_semantic_only_frames + filter_overruled_frames));
    add("filter_semantic_only_frames", static_cast<double>(filter_semantic_only_frames));
    add("filter_overruled_frames", static_cast<double>(filter_overruled_frames));
    add("filter_kept_by_degradation", static_cast<double>(filter_kept_by_degradation));
    add("filter_overruled_initializations", static_cast<double>(filter_overruled_initializations));
  }
  if (relocalization) {
    add("relocalization_attempts", static_cast<double>(relocalization->attempts));
    add("relocalizations", static_cast<double>(relocalization->successes + arm_relocalizations));
    add("relocalizations_from_arm", static_cast<double>(arm_relocalizations));
  }
  if (loop_closing) {
    add("loops_closed", static_cast<double>(loop_closing->loops.size()));
    add("global_ba_runs", static_cast<double>(loop_closing->global_ba_runs));
  }
  if (breathing) {
    const BreathingCompensationReport& r = breathing->report;
    add("breathing_fits", static_cast<double>(r.fits));
    add("breathing_fit_ms_total", r.fit_ms_total);
    add("breathing_first_fit_s", r.first_fit_time_s);
    add("breathing_compensated_points", static_cast<double>(r.compensated_points));
    add("breathing_world_shift_first_m", r.first_world_shift_m);
    add("breathing_world_shift_last_m", r.world_shift_m);
    add("breathing_refined_frames", static_cast<double>(breathing->refined_frames));
    const BreathingModel& model = breathing->model;
    if (model.valid) {
      std::vector<double> amplitudes;
      for (const BreathingPoint& p : model.points)
        if (p.breathing) amplitudes.push_back(p.amplitude);
      add("breathing_rate_per_minute", model.rate_per_minute());
      add("breathing_points", static_cast<double>(model.breathing_points));
      if (!amplitudes.empty()) add("breathing_amplitude_median_m", percentile(amplitudes, 0.5));
      add("breathing_residual_rms_m", model.residual_rms_3d);
      add("breathing_static_rms_m", model.static_rms_3d);
    }
  }
  return m;
}

std::vector<std::string> SlamStatistics::events() const {
  std::vector<std::string> lines;
  if (loop_closing)
    for (const LoopClosure& c : loop_closing->loops) {
      char line[200];
      std::snprintf(line, sizeof line,
                    "loop closed at t = %.3f s: keyframe %llu with %llu, correction %.2f mm %.2f deg", c.timestamp,
                    static_cast<unsigned long long>(c.keyframe_id), static_cast<unsigned long long>(c.loop_keyframe_id),
                    c.translation_m * 1000, c.rotation_deg);
      lines.push_back(line);
    }
  if (breathing)
    for (const std::string& line : breathing->report.log) lines.push_back("breathing model fit at " + line);
  return lines;
}

}  // namespace mspipe::slam
