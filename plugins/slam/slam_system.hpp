// The whole SLAM as one plain object (what the slam.orb stage adapts): checks
// and converts each input frame, extracts features, tracks, maps (in a
// worker thread or inline), relocalises and closes loops (when its options
// say so), and gives the trajectory, the keyframes, the map and its
// statistics at the end.
//
//   SlamOptions o;  o.mode = SensorMode::kStereo;
//   SlamSystem slam(o, vocabulary);
//   for (const Frame& f : frames) { FrameResult r = slam.process(f); ... }
//   slam.finish();
//   Trajectory t = slam.trajectory();
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dynamic/filter_stack.hpp"
#include "features/bow_vocabulary.hpp"
#include "features/orb_extractor.hpp"
#include "features/stereo_matching.hpp"
#include "map_files/map_file.hpp"
#include "mspipe/io/tum.hpp"
#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/pose.hpp"
#include "place_recognition/loop_closer.hpp"
#include "place_recognition/relocalizer.hpp"
#include "tracking/local_mapping.hpp"
#include "tracking/map.hpp"
#include "tracking/tracking.hpp"

namespace mspipe::slam {

struct SlamOptions {
  SensorMode mode = SensorMode::kMonocular;
  OrbExtractorOptions extractor;
  /// Features per image until the map is initialised; 0: twice
  /// extractor.num_features for monocular (ORB-SLAM: initialisation matches
  /// only level-0 features), the same for stereo/RGB-D.
  int init_num_features = 0;
  StereoMatchingOptions stereo;
  TrackingOptions tracking;
  LocalMappingOptions mapping;
  /// RGB-D: the virtual stereo baseline that sets how far depth is trusted
  /// (bf = baseline x fx; ORB-SLAM: ~0.08 m for a Kinect), > 0.
  double rgbd_baseline_m = 0.08;
  /// Points nearer than this many baselines are "close" (reliable depth), > 0.
  double close_depth_baselines = 40.0;
  /// Local mapping in its own thread (parallel runs) or inline (deterministic).
  bool mapping_thread = true;
  /// When tracking is lost: vocabulary candidates, PnP RANSAC, pose optimisation (BowRelocalizer).
  bool relocalization = true;
  RelocalizationOptions relocalizer;
  /// Loop detection and correction (LoopCloser; Sim(3) for monocular, SE(3)
  /// otherwise), in a thread when mapping_thread is set.
  bool loop_closing = true;
  /// Dynamic-feature filters run on every frame before pose estimation.
  FilterStackOptions filters;
  /// Returns an empty string when valid, else the first problem (field, value, bound).
  std::string validate() const;
};

/// Thrown for a frame the SLAM cannot use (wrong image type, missing or
/// changing camera model, stereo images of different sizes, RGB-D without depth).
class InputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct FrameResult {
  std::uint64_t index = 0;  ///< position in the SLAM's stream, from 0
  double timestamp = 0.0;
  TrackingState state = TrackingState::kNotInitialized;
  bool valid = false;  ///< has a pose
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  int features = 0, matches = 0, inliers = 0;
  int rejected_mask = 0;
  std::vector<int> rejected_by_filter;  ///< per filter, in filters().names() order
  bool keyframe = false;
  bool initialized_here = false;
  double time_ms = 0.0;     ///< wall time of process() without inline local mapping (tracking)
  double mapping_ms = 0.0;  ///< inline local mapping of the keyframes made here (0 with the mapping thread)
  double filter_ms = 0.0;   ///< the dynamic-feature filters, input included (part of time_ms)
};

/// What a run did, for reports (SlamSystem::statistics()).
struct SlamStatistics {
  std::size_t frames = 0;
  std::size_t lost_frames = 0;     ///< frames that ended in state lost
  std::size_t tracked_frames = 0;  ///< frames with a pose
  bool initialized = false;
  /// Frames before the first initialisation (a late start is invisible in tracked_fraction).
  std::size_t frames_before_initialization = 0;
  std::size_t tracked_after_initialization = 0;
  /// Tracking and filter time per frame (FrameResult::time_ms, filter_ms), over every frame.
  std::vector<double> track_ms, filter_ms;
  std::int64_t rejected_mask = 0;                              ///< features on the frames' masks
  std::vector<std::pair<std::string, std::int64_t>> rejected;  ///< per filter, in the filters' order
  std::size_t keyframes = 0, map_points = 0;
  double scale = 1.0, initial_scale = 1.0;
  int initializations = 0;
  /// The Atlas (map.hpp): maps started after a loss, merges, and maps left at the end.
  std::size_t maps_created = 0, maps_merged = 0, maps = 0;
  std::uint64_t occluder_features = 0;       ///< see TrackingOptions::occluder_depth_ratio
  int arm_relocalizations = 0;               ///< see Tracker::arm_relocalizations()
  int filter_overruled_initializations = 0;  ///< see Tracker::filter_overruled_initializations()
  int backfilled_frames = 0;                 ///< see Tracker::backfilled_frames()
  /// Frames with a pose in the final trajectory (tracked ones, backfilled ones).
  std::size_t posed_frames = 0;
  LocalMappingStats mapping;
  std::optional<RelocalizationStats> relocalization;  ///< with relocalization on
  std::optional<LoopClosingStats> loop_closing;       ///< with loop_closing on
  /// The dynamic-feature filters: per filter (FeatureFilterStack::counts()),
  /// frames filtered, and the verdicts the stack degraded.
  std::vector<FilterCount> filter_counts;
  std::uint64_t filtered_frames = 0, filter_semantic_only_frames = 0, filter_overruled_frames = 0;
  std::uint64_t filter_kept_by_degradation = 0;
  /// With the breathing model on: its fitting report, the model, the frames refined by it.
  struct Breathing {
    BreathingCompensationReport report;
    BreathingModel model;
    int refined_frames = 0;
  };
  std::optional<Breathing> breathing;

  /// Of the frames from the first initialisation on; 0 when it never was.
  double tracked_fraction() const;
  /// Of every frame; 0 without frames.
  double tracked_fraction_all() const;
  /// Every figure as (name, value), in a stable order: what slam.orb reports
  /// as its metrics (docs/slam.md names them).
  std::vector<std::pair<std::string, double>> metrics() const;
  /// What happened, one line each: loops closed, breathing fits.
  std::vector<std::string> events() const;
};

/// A map point for export.
struct ExportedPoint {
  std::uint64_t id = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  cv::Vec3b colour{0, 0, 0};  ///< BGR
  int observations = 0;
  int label = -1;  ///< the class its observations saw most often; -1: the frames had no labels
};

class SlamSystem {
 public:
  /// Throws std::invalid_argument when the options are invalid, mspipe::ConfigError
  /// naming the problem when the filters are (unknown name or parameter, bad value).
  SlamSystem(const SlamOptions& options, std::shared_ptr<const BowVocabulary> vocabulary);
  ~SlamSystem();
  SlamSystem(const SlamSystem&) = delete;
  SlamSystem& operator=(const SlamSystem&) = delete;

  /// Tracks one frame; `kinematics`: the robot's measured pose of this frame.
  /// Throws InputError for an unusable frame.
  FrameResult process(const Frame& frame, const CameraPose* kinematics = nullptr);
  /// Localises this run in a map saved by save_map() (map_file.hpp) instead of
  /// starting an empty one: the first frames are relocalised in it (the
  /// tracker needs a Relocalizer), then tracking and mapping go on in it.
  /// Call before the first process(). Throws mspipe::DataError naming the
  /// file when it cannot be read or was saved with another sensor mode,
  /// pyramid or vocabulary; the first frame's camera must match the file's
  /// (InputError otherwise). `keep_motions`: the points keep the file's
  /// breathing motions (phases on the saving run's clock); false: they start
  /// static at their rest positions.
  LoadedMap load_map(const std::string& path, bool keep_motions = false);

  /// Drains and stops local mapping, then refines the kinematic alignment once
  /// more. Idempotent; process() must not be called afterwards.
  void finish();

  /// Every frame with a pose, in input order, at the map's current state.
  Trajectory trajectory() const;
  /// Every frame, with nullopt where it has no pose.
  std::vector<TumRow> frame_poses() const;
  /// The live keyframes, by id (keyframes_only set).
  Trajectory keyframe_trajectory() const;
  std::vector<ExportedPoint> map_points() const;

  std::size_t num_keyframes() const;
  std::size_t num_points() const;
  /// See Tracker::scale().
  double scale() const;
  double initial_scale() const;
  int initializations() const;
  LocalMappingStats mapping_stats() const;
  /// What process() returned for every frame so far, in input order.
  const std::vector<FrameResult>& frame_results() const { return results_; }
  /// The run's counts and times (call after finish() for the final ones).
  SlamStatistics statistics() const;
  const SlamOptions& options() const { return options_; }
  /// The configured filters (names() in order; counts() per filter).
  const FeatureFilterStack& filters() const { return *filters_; }

  /// The relocaliser and loop closer the options asked for, else null.
  const BowRelocalizer* relocalizer() const { return relocalizer_.get(); }
  const LoopCloser* loop_closer() const { return closer_.get(); }

  /// For map files and tools built on top.
  Map& map() { return *map_; }
  Tracker& tracker() { return *tracker_; }
  LocalMapper& mapper() { return *mapper_; }
  const BowVocabulary& vocabulary() const { return *vocabulary_; }

 private:
  void set_up_camera(const Frame& frame);
  void check_frame(const Frame& frame) const;

  SlamOptions options_;
  std::shared_ptr<const BowVocabulary> vocabulary_;
  std::unique_ptr<OrbExtractor> extractor_, init_extractor_;
  std::shared_ptr<const ScalePyramid> pyramid_;
  std::shared_ptr<const SlamCamera> camera_;
  std::unique_ptr<FeatureFilterStack> filters_;
  // Before the map, mapper and tracker, so that they outlive them (the tracker
  // and mapper call them).
  std::unique_ptr<BowRelocalizer> relocalizer_;
  std::unique_ptr<LoopCloser> closer_;
  std::unique_ptr<Map> map_;
  std::unique_ptr<LocalMapper> mapper_;
  std::unique_ptr<Tracker> tracker_;
  std::uint64_t next_index_ = 0;
  std::vector<FrameResult> results_;
  std::optional<LoadedMap> loaded_;  ///< the map file this run started from
  bool finished_ = false;
};

}  // namespace mspipe::slam
