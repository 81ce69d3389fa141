// slam.orb: the stage adapter over SlamSystem (slam_system.hpp).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "features/bow_vocabulary.hpp"
#include "map_files/map_export.hpp"
#include "map_files/map_file.hpp"
#include "mspipe/io/tum.hpp"
#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/point_cloud.hpp"
#include "mspipe/payloads/pose.hpp"
#include "mspipe/payloads/surgical_labels.hpp"
#include "mspipe/plugin.hpp"
#include "orb_slam_params.hpp"
#include "slam_system.hpp"
#include "vocabulary_location.hpp"

namespace mspipe::slam {
namespace {

namespace fs = std::filesystem;

// The map as a PointCloud payload: positions, normals, colours, and the labels when every point has one.
PointCloud map_cloud(const std::vector<ExportedPoint>& points, double timestamp) {
  auto cloud = std::make_shared<PointCloud::Cloud>();
  cloud->reserve(points.size());
  for (const ExportedPoint& e : points) {
    PointCloud::Point q;
    q.x = static_cast<float>(e.position.x());
    q.y = static_cast<float>(e.position.y());
    q.z = static_cast<float>(e.position.z());
    q.normal_x = static_cast<float>(e.normal.x());
    q.normal_y = static_cast<float>(e.normal.y());
    q.normal_z = static_cast<float>(e.normal.z());
    q.b = e.colour[0];
    q.g = e.colour[1];
    q.r = e.colour[2];
    cloud->push_back(q);
  }
  PointCloud map;
  map.timestamp = timestamp;
  map.points = cloud;
  map.has_normals = true;
  const bool labelled =
      !points.empty() && std::all_of(points.begin(), points.end(), [](const ExportedPoint& e) { return e.label >= 0; });
  if (labelled)
    for (const ExportedPoint& e : points) map.labels.push_back(static_cast<std::uint16_t>(std::min(e.label, 65535)));
  return map;
}

class OrbSlamStage : public Stage {
 public:
  static StageSpec spec() {
    StageSpec s("slam.orb", "ORB-SLAM2-class visual SLAM (monocular, stereo, RGB-D) with kinematic scale");
    s.description(
         "Tracks every frame against a keyframe map (ORB features, constant-velocity and reference-keyframe "
         "tracking, local-map tracking, Ceres pose optimisation), builds the map in local mapping "
         "(triangulation, point and keyframe culling, local BA) and initialises monocular maps from two views "
         "(homography or fundamental matrix by S_H/(S_H+S_F), thesis eq. 6.2). With 'kinematics' connected "
         "(monocular) the map is metric and in the robot's world frame: eq. 6.3 at initialisation, then refined "
         "by a least-squares fit of every tracked frame to its measured pose; stereo/RGB-D maps start at the "
         "first measured pose. When tracking is lost it relocalises (relocalization); loops are closed (loop_closing); "
         "save_map_file writes the map for a later run. Dynamic-feature filters (filters, filter_params) run on each "
         "frame before pose "
         "estimation; features on the frame's mask are never used. Stereo frames must be rectified. Outputs: a "
         "pose per frame (valid=false when not tracked), and at end of stream the trajectory of every tracked "
         "frame (after the map's final corrections), the keyframes and the map. Artifacts: trajectory_file, "
         "keyframes_file (TUM; lost frames as '# t lost' lines), map_file (PLY), tracking_file (CSV). Metrics: "
         ".track_ms_median/.track_ms_p95 (per frame, excluding inline mapping), .filter_ms_median/.filter_ms_p95 "
         "(the dynamic-feature filters' part of it, input included), .filter_ms_mean.<filter> (its evaluate() per "
         "filtered frame), .tracked_fraction (frames "
         "tracked from the first initialisation on), .tracked_fraction_all (of every frame, as tracked), "
         ".posed_fraction (of every frame, with a pose in the final trajectory), .backfilled_frames (monocular "
         "frames from before the map posed once it existed: init_backfill_frames), .frames, .lost_frames, .keyframes, "
         ".map_points, .scale "
         "(total scale applied to the unit map: kinematic or 1/median depth; 1 for stereo/RGB-D), "
         ".scale_initial (eq. 6.3), .initializations, .rejected_mask and .rejected.<filter> (features), "
         ".filter_degraded_frames (verdicts the stack overruled: .filter_semantic_only_frames kept the semantic "
         "verdict alone, .filter_overruled_frames none), .filter_kept_by_degradation (features), "
         ".filter_overruled_initializations (monocular maps that kept the rejected features: what the filters "
         "left was too small for a map), .keyframes_created, .keyframes_culled, .maps_created (maps of the Atlas "
         "started after a loss that got keyframes), .maps_merged, .maps (left at the end).")
        .input<Frame>("frames", "camera frames: mono, rectified stereo, or colour + depth (CV_32FC1 m)")
        .input<CameraPose>("kinematics", "the robot's camera pose per frame (T_world_camera), zipped with frames",
                           kPortOptional)
        .output<CameraPose>("poses", "T_world_camera per frame, valid=false when not tracked (never dropped)")
        .output<Trajectory>("trajectory", "every tracked frame, at end of stream")
        .output<Trajectory>("keyframes", "the keyframes (keyframes_only), at end of stream")
        .output<Trajectory>("measured",
                            "the kinematic camera poses it was given (input 'kinematics'), at end of stream: with "
                            "'trajectory', how far the SLAM and the arm disagree (a moving scene)")
        .output<PointCloud>("map", "map points with normal (mean viewing direction) and observing colour");
    std::vector<ParamSpec> params;
    OptionBinder declaring = OptionBinder::declaring(params);
    OrbSlamSettings defaults;
    bind(declaring, defaults);
    for (ParamSpec& p : params) s.param(std::move(p));
    return s;
  }

  void configure(const Params& p) override {
    OptionBinder reading = OptionBinder::reading(p);
    bind(reading, settings_);
    SlamOptions& o = settings_.slam;
    o.filters.catalog = &context().extensions();  // filters of every loaded plugin
    if (o.tracking.breathing.enabled && o.mode == SensorMode::kMonocular && !settings_.breathing_monocular_experimental)
      throw ConfigError(
          "breathing_model in monocular mode is experimental: fitted to rays from the arm's poses, it made tracking "
          "diverge where the arm's bias drifts more than the tissue breathes (docs/medical-slam.md, \"Monocular "
          "breathing on the realistic scene\"); set breathing_monocular_experimental: true to run it");
    if (!settings_.load_map_file.empty() && !o.relocalization)
      throw ConfigError(
          "load_map_file needs relocalization: true (the first frames are relocalised in the loaded map)");
    if (const std::string e = o.validate(); !e.empty()) throw ConfigError(e);

    const fs::path vocabulary_file =
        settings_.vocabulary.empty() ? builtin_vocabulary() : fs::path(settings_.vocabulary);
    const auto t0 = std::chrono::steady_clock::now();
    std::shared_ptr<const BowVocabulary> vocabulary;
    try {
      vocabulary = std::make_shared<const BowVocabulary>(BowVocabulary::load(vocabulary_file.string()));
    } catch (const std::exception& e) {
      throw DataError(vocabulary_file.string(), e.what());
    }
    context().metric("vocabulary_load_ms",
                     std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    context().metric("vocabulary_words", static_cast<double>(vocabulary->size()));
    try {
      system_ = std::make_unique<SlamSystem>(o, vocabulary);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(e.what());
    }
    if (!settings_.load_map_file.empty()) {
      const LoadedMap info =
          system_->load_map(settings_.load_map_file, settings_.load_map_motions);  // DataError naming the file
      context().metric("loaded_map_keyframes", static_cast<double>(info.header.keyframes));
      context().metric("loaded_map_points", static_cast<double>(info.header.points));
      context().metric("loaded_map_ms", info.load_ms);
      context().metric("loaded_map_breathing_points", static_cast<double>(info.breathing_points));
    }
  }

  Flow process(const Inputs& in, Outputs& out) override {
    const auto frame = in.get<Frame>("frames");
    const auto kinematics = in.get<CameraPose>("kinematics");
    FrameResult r;
    try {
      if (settings_.use_frame_mask || frame->mask.empty()) {
        r = system_->process(*frame, kinematics.get());
      } else {
        Frame unmasked = *frame;  // cv::Mat headers: no pixel copy
        unmasked.mask = cv::Mat();
        r = system_->process(unmasked, kinematics.get());
      }
    } catch (const InputError& e) {
      throw DataError(frame->source.empty() ? "input 'frames'" : frame->source, e.what());
    }
    CameraPose pose;
    pose.timestamp = r.timestamp;
    pose.valid = r.valid;
    pose.T_world_camera = r.T_world_camera;
    out.emit("poses", std::move(pose), r.timestamp);
    return Flow::kContinue;
  }

  void finish(Outputs& out) override {
    auto& ctx = context();
    system_->finish();
    const std::vector<FrameResult>& frames = system_->frame_results();
    const Trajectory keyframes = system_->keyframe_trajectory();
    const std::vector<ExportedPoint> points = system_->map_points();
    const double t_end = frames.empty() ? 0.0 : frames.back().timestamp;

    TumWriteOptions tum;
    tum.header = "# timestamp tx ty tz qx qy qz qw (T_world_camera); untracked frames: '# timestamp lost'";
    tum.pose_decimals = 9;
    write_tum_rows(ctx.artifact_path(settings_.trajectory_file), system_->frame_poses(), tum);
    std::vector<TumRow> keyframe_rows;
    for (const StampedPose& k : keyframes.poses) keyframe_rows.push_back({k.timestamp, k.T_world_camera});
    write_tum_rows(ctx.artifact_path(settings_.keyframes_file), keyframe_rows, tum);
    write_map_ply(ctx.artifact_path(settings_.map_file).string(), points);
    write_tracking_csv(ctx.artifact_path(settings_.tracking_file).string(), frames, system_->filters().names());

    PointCloud map = map_cloud(points, t_end);
    if (!map.labels.empty()) {  // the semantic map
      if (!settings_.semantic_map_file.empty())
        write_semantic_map_ply(ctx.artifact_path(settings_.semantic_map_file).string(), points);
      std::map<int, int> per_label;
      for (const ExportedPoint& e : points) ++per_label[e.label];
      for (const auto& [label, n] : per_label)
        ctx.metric("semantic_map." + surgical_label_name(label), static_cast<double>(n));
    }
    out.emit("trajectory", system_->trajectory(), t_end);
    out.emit("keyframes", keyframes, t_end);
    {
      Trajectory measured;
      std::lock_guard<std::mutex> lock(system_->map().mutex());
      for (const TrajectoryRecord& r : system_->tracker().records())
        if (r.has_kinematics) measured.poses.push_back({r.timestamp, r.kinematic_T_world_camera});
      out.emit("measured", std::move(measured), t_end);
    }
    out.emit("map", std::move(map), t_end);

    const SlamStatistics stats = system_->statistics();
    for (const auto& [name, value] : stats.metrics()) ctx.metric(name, value);
    for (const std::string& line : stats.events()) ctx.info(line);
    if (stats.breathing) write_breathing(stats.breathing->model, stats.breathing->report);
    if (!settings_.save_map_file.empty() && stats.keyframes > 0) {
      const MapFileHeader h = save_map(ctx.artifact_path(settings_.save_map_file).string(), system_->map(),
                                       settings_.slam.mode, system_->vocabulary());
      ctx.metric("saved_map_bytes", static_cast<double>(h.bytes));
    }
    if (!stats.initialized) ctx.warn("the map was never initialised: no pose was estimated");
    char summary[200];
    std::snprintf(summary, sizeof summary, "%zu frames, %zu tracked after initialisation, %zu keyframes, %zu points",
                  stats.frames, stats.tracked_after_initialization, stats.keyframes, stats.map_points);
    ctx.info(summary);
  }

 private:
  // The breathing model's files, or why there is none.
  void write_breathing(const BreathingModel& m, const BreathingCompensationReport& r) {
    auto& ctx = context();
    if (!m.valid) {
      ctx.warn("breathing_model: no breathing model was fitted (" +
               (r.attempts == 0 ? std::string("the tracks never spanned breathing_fit_after_s") : m.reason) +
               "): the tissue was tracked as static");
      return;
    }
    const std::string& model_file = settings_.breathing_model_file;
    try {
      if (!model_file.empty()) write_breathing_model(ctx.artifact_path(model_file).string(), m);
      if (!settings_.breathing_plot_file.empty()) {
        std::lock_guard<std::mutex> lock(system_->map().mutex());
        write_breathing_plot(ctx.artifact_path(settings_.breathing_plot_file).string(), m,
                             system_->tracker().breathing()->tracks(system_->tracker().scale()));
      }
    } catch (const std::runtime_error& e) {
      throw DataError(ctx.artifact_path(model_file).string(), e.what());
    }
  }

  OrbSlamSettings settings_;
  std::unique_ptr<SlamSystem> system_;
};

}  // namespace
}  // namespace mspipe::slam

MSPIPE_STAGE(mspipe::slam::OrbSlamStage)
