#include "slam_system.hpp"

#include <chrono>
#include <cmath>
#include <sstream>

#include <opencv2/imgproc.hpp>

namespace mspipe::slam {

std::string SlamOptions::validate() const {
  if (std::string e = extractor.validate(); !e.empty()) return "extractor: " + e;
  if (std::string e = stereo.validate(); !e.empty()) return "stereo: " + e;
  if (std::string e = tracking.validate(); !e.empty()) return "tracking: " + e;
  if (std::string e = mapping.validate(); !e.empty()) return "mapping: " + e;
  if (std::string e = filters.validate(); !e.empty()) return "filters: " + e;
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
}

SlamSystem::~SlamSystem() {
  if (mapper_) mapper_->finish();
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

LoadedMap SlamSystem::load_map(const std::string& path) {
  if (next_index_ > 0) throw std::logic_error("SlamSystem::load_map after the first frame");
  MapLoadExpectations expect;
  expect.mode = options_.mode;
  expect.pyramid_levels = options_.extractor.num_levels;
  expect.pyramid_factor = options_.extractor.scale_factor;
  if (options_.mode == SensorMode::kRgbd) expect.baseline_m = options_.rgbd_baseline_m;
  loaded_ = slam::load_map(path, *map_, *vocabulary_, expect);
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
  return r;
}

void SlamSystem::finish() {
  if (finished_) return;
  finished_ = true;
  mapper_->finish();
  if (options_.mode == SensorMode::kMonocular && options_.tracking.kinematic_refinement)
    tracker_->refine_kinematic_alignment();
  tracker_->refine_poses_with_breathing_model();
}

std::vector<std::pair<double, std::optional<Eigen::Isometry3d>>> SlamSystem::frame_poses() const {
  std::lock_guard<std::mutex> lock(map_->mutex());
  std::vector<std::pair<double, std::optional<Eigen::Isometry3d>>> out;
  out.reserve(tracker_->records().size());
  for (const TrajectoryRecord& r : tracker_->records()) {
    std::optional<Eigen::Isometry3d> T_wc;
    if (const auto T_cw = tracker_->pose_of(r)) T_wc = T_cw->inverse();
    out.emplace_back(r.timestamp, T_wc);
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
  for (const KeyFramePtr& kf : map_->keyframes()) t.poses.push_back({kf->timestamp, kf->T_wc()});
  std::stable_sort(t.poses.begin(), t.poses.end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.timestamp < b.timestamp; });
  return t;
}

std::vector<ExportedPoint> SlamSystem::map_points() const {
  std::lock_guard<std::mutex> lock(map_->mutex());
  std::vector<ExportedPoint> out;
  for (const MapPointPtr& p : map_->points()) {
    if (p->bad()) continue;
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

}  // namespace mspipe::slam
