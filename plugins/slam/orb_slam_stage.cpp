// slam.orb: the stage adapter over SlamSystem (slam_system.hpp).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <boost/dll/runtime_symbol_info.hpp>

#include "bow_vocabulary.hpp"
#include "loop_closer.hpp"
#include "map_export.hpp"
#include "map_file.hpp"
#include "mspipe/artifact.hpp"
#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/point_cloud.hpp"
#include "mspipe/payloads/pose.hpp"
#include "mspipe/payloads/surgical_labels.hpp"
#include "mspipe/plugin.hpp"
#include "mspipe/statistics.hpp"
#include "relocalizer.hpp"
#include "slam_system.hpp"

namespace mspipe::slam {
namespace {

namespace fs = std::filesystem;

// The committed vocabulary: next to the plugin (installed or built), else in
// the source tree this plugin was built from.
fs::path builtin_vocabulary() {
  std::vector<fs::path> tried;
  try {
    const fs::path here = fs::path(boost::dll::this_line_location().string()).parent_path();
    tried.push_back((here / MSPIPE_SLAM_DATA_FROM_PLUGIN / MSPIPE_SLAM_VOCABULARY_NAME).lexically_normal());
  } catch (const std::exception&) {
  }
  tried.emplace_back(MSPIPE_SLAM_SOURCE_VOCABULARY);
  for (const fs::path& p : tried)
    if (fs::is_regular_file(p)) return p;
  std::string list;
  for (const fs::path& p : tried) list += (list.empty() ? "" : ", ") + p.string();
  throw ConfigError("the built-in SLAM vocabulary is missing (looked in " + list +
                    "): set 'vocabulary' to a .msvoc file");
}

SensorMode parse_mode(const std::string& m) {
  if (m == "stereo") return SensorMode::kStereo;
  if (m == "rgbd") return SensorMode::kRgbd;
  return SensorMode::kMonocular;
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
         "tracked from the first initialisation on), .frames, .lost_frames, .keyframes, .map_points, .scale "
         "(total scale applied to the unit map: kinematic or 1/median depth; 1 for stereo/RGB-D), "
         ".scale_initial (eq. 6.3), .initializations, .rejected_mask and .rejected.<filter> (features), "
         ".filter_degraded_frames (verdicts the stack overruled: .filter_semantic_only_frames kept the semantic "
         "verdict alone, .filter_overruled_frames none), .filter_kept_by_degradation (features).")
        .input<Frame>("frames", "camera frames: mono, rectified stereo, or colour + depth (CV_32FC1 m)")
        .input<CameraPose>("kinematics", "the robot's camera pose per frame (T_world_camera), zipped with frames",
                           kPortOptional)
        .output<CameraPose>("poses", "T_world_camera per frame, valid=false when not tracked (never dropped)")
        .output<Trajectory>("trajectory", "every tracked frame, at end of stream")
        .output<Trajectory>("keyframes", "the keyframes (keyframes_only), at end of stream")
        .output<Trajectory>("measured",
                            "the kinematic camera poses it was given (input 'kinematics'), at end of stream: with "
                            "'trajectory', how far the SLAM and the arm disagree (a moving scene)")
        .output<PointCloud>("map", "map points with normal (mean viewing direction) and observing colour")
        .param(ParamSpec::text("mode", "monocular").one_of({"monocular", "stereo", "rgbd"}).help("sensor"))
        .param(ParamSpec::path("vocabulary", "").help("bag-of-words vocabulary (.msvoc); '': the built-in one"))
        .param(ParamSpec::integer("features", 1000).range(50, 20000).help("ORB features per image"))
        .param(ParamSpec::integer("init_features", 0)
                   .range(0, 20000)
                   .help("features per image until the map exists; 0: 2 x 'features' for monocular (ORB-SLAM), "
                         "'features' for stereo/RGB-D"))
        .param(ParamSpec::real("scale_factor", 1.2).greater_than(1).max(2).help("pyramid scale between levels"))
        .param(ParamSpec::integer("levels", 8).range(1, 16).help("pyramid levels"))
        .param(ParamSpec::integer("fast_threshold", 20).range(1, 255).help("FAST threshold tried first"))
        .param(ParamSpec::integer("min_fast_threshold", 7).range(1, 255).help("FAST fallback threshold"))
        .param(ParamSpec::real("homography_ratio", 0.45)
                   .greater_than(0)
                   .max(0.999)
                   .help("monocular initialisation: homography when S_H/(S_H+S_F) is above (thesis eq. 6.2)"))
        .param(ParamSpec::real("init_min_parallax_deg", 1.0).range(0, 30).unit("deg").help("monocular initialisation"))
        .param(ParamSpec::integer("init_min_matches", 100).range(8, 10000).help("monocular initialisation"))
        .param(ParamSpec::integer("init_max_octave", 1)
                   .range(0, 31)
                   .help("monocular initialisation: when level 0 gives fewer than init_min_matches, pyramid "
                         "levels 0 to this are matched between the views (0: level 0 only, as ORB-SLAM2)"))
        .param(ParamSpec::integer("init_max_motions", TrackingOptions{}.init_max_motions)
                   .range(1, 5)
                   .help("monocular initialisation: rigid motions separated between the views; the tissue's is "
                         "chosen by the arm's poses (kinematics), else by its spread over the view (1: one H/F "
                         "RANSAC, as ORB-SLAM2)"))
        .param(ParamSpec::real("rgbd_baseline_m", 0.08)
                   .greater_than(0)
                   .max(10)
                   .unit("m")
                   .help("RGB-D: virtual baseline for the depth's weight (bf = baseline x fx)"))
        .param(ParamSpec::real("close_depth_baselines", 40)
                   .greater_than(0)
                   .help("stereo/RGB-D: depth (in baselines) below which a point is close"))
        .param(ParamSpec::integer("max_frames_between_keyframes", 30)
                   .range(1, 100000)
                   .help("insert a keyframe at least this often (ORB-SLAM: the frame rate)"))
        .param(ParamSpec::flag("kinematic_refinement", true)
                   .help("monocular + kinematics: refine eq. 6.3's scale with every tracked frame"))
        .param(ParamSpec::flag("parallel", true)
                   .help("local mapping in its own thread; false: inline after each keyframe (deterministic, "
                         "for reproducible runs; the stage cannot see --sequential)"))
        .param(ParamSpec::integer("seed", 0).min(0).help("RANSAC seed"))
        .param(ParamSpec::flag("relocalization", true)
                   .help("when tracking is lost: vocabulary candidates, PnP RANSAC, pose optimisation"))
        .param(ParamSpec::flag("loop_closing", true)
                   .help("loop detection, Sim(3) (monocular) / SE(3) correction, pose graph and global BA"))
        .param(ParamSpec::flag("use_frame_mask", true)
                   .help("skip features on the frames' mask (e.g. segmentation.labels_to_mask); false: ignore "
                         "the mask, e.g. the synthetic scene's ground-truth instrument mask in a no-filter baseline"))
        .param(ParamSpec::flag("breathing_model", false)
                   .help("fit the breathing-motion model (thesis eq. 7.1) to the tracked points' measured motion "
                         "(needs kinematics) and track and map with every point where it is at the frame's time"))
        .param(ParamSpec::real("breathing_fit_after_s", 5.0)
                   .greater_than(0)
                   .unit("s")
                   .help("breathing_model: first fit once the tracks span this long (>= 1 breathing cycle)"))
        .param(ParamSpec::real("breathing_refit_every_s", 2.0)
                   .greater_than(0)
                   .unit("s")
                   .help("breathing_model: refit with all samples this often"))
        .param(ParamSpec::artifact("breathing_model_file", "breathing_model.yaml")
                   .help("artifact (breathing_model): rate, and each point's centre, direction, amplitude, phase"))
        .param(ParamSpec::artifact("breathing_plot_file", "breathing_fit.png")
                   .help("artifact (breathing_model): measured against fitted motion of a few points (Fig. 7.1c)"))
        .param(ParamSpec::path("load_map_file", "")
                   .help("a .msmap file (save_map_file of an earlier run) to localise in instead of starting an "
                         "empty map; needs relocalization"))
        .param(ParamSpec::artifact("save_map_file", "")
                   .help("artifact: the map as a .msmap file a later run can localise in ('': not saved)"))
        .param(ParamSpec::artifact("trajectory_file", "trajectory.tum").help("artifact: every frame (TUM)"))
        .param(ParamSpec::artifact("keyframes_file", "keyframes.tum").help("artifact: keyframes (TUM)"))
        .param(ParamSpec::artifact("map_file", "map.ply").help("artifact: the map (PLY)"))
        .param(ParamSpec::artifact("tracking_file", "tracking.csv").help("artifact: per-frame state and counts"))
        .param(ParamSpec::artifact("semantic_map_file", "semantic_map.ply")
                   .help("artifact when the frames carry labels: the map points with their most frequent label, "
                         "coloured by Table 7.1 (thesis Fig. 7.8); the 'map' output then carries the labels too"));
    for (ParamSpec& p : FilterStackOptions::param_specs()) s.param(std::move(p));
    return s;
  }

  void configure(const Params& p) override {
    SlamOptions o;
    o.mode = parse_mode(p.text("mode"));
    o.extractor.num_features = static_cast<int>(p.integer("features"));
    o.init_num_features = static_cast<int>(p.integer("init_features"));
    o.extractor.scale_factor = p.real("scale_factor");
    o.extractor.num_levels = static_cast<int>(p.integer("levels"));
    o.extractor.fast_threshold = static_cast<int>(p.integer("fast_threshold"));
    o.extractor.min_fast_threshold = static_cast<int>(p.integer("min_fast_threshold"));
    o.tracking.homography_ratio = p.real("homography_ratio");
    o.tracking.init_min_parallax_deg = p.real("init_min_parallax_deg");
    o.tracking.init_min_matches = static_cast<int>(p.integer("init_min_matches"));
    o.tracking.init_max_octave = static_cast<int>(p.integer("init_max_octave"));
    o.tracking.init_max_motions = static_cast<int>(p.integer("init_max_motions"));
    o.tracking.max_frames_between_keyframes = static_cast<int>(p.integer("max_frames_between_keyframes"));
    o.tracking.kinematic_refinement = p.flag("kinematic_refinement");
    o.tracking.seed = static_cast<std::uint64_t>(p.integer("seed"));
    o.rgbd_baseline_m = p.real("rgbd_baseline_m");
    o.close_depth_baselines = p.real("close_depth_baselines");
    o.mapping_thread = p.flag("parallel");
    o.filters = FilterStackOptions::from_params(p);
    o.filters.catalog = &context().extensions();  // filters of every loaded plugin
    o.tracking.breathing.enabled = p.flag("breathing_model");
    o.tracking.breathing.fit_after_s = p.real("breathing_fit_after_s");
    o.tracking.breathing.refit_every_s = p.real("breathing_refit_every_s");
    o.tracking.breathing.history_s = std::max(o.tracking.breathing.history_s, o.tracking.breathing.fit_after_s);
    if (o.tracking.breathing.enabled && o.mode == SensorMode::kMonocular)
      throw ConfigError(context().node_name() +
                        ": breathing_model needs measured depth (mode stereo or rgbd): a monocular map rides with "
                        "the breathing tissue, so its points' own motion cannot be measured");
    breathing_model_file_ = p.text("breathing_model_file");
    breathing_plot_file_ = p.text("breathing_plot_file");
    if (const std::string e = o.validate(); !e.empty()) throw ConfigError(e);

    const fs::path vocabulary_file =
        p.path("vocabulary").empty() ? builtin_vocabulary() : fs::path(p.path("vocabulary"));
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
    } catch (const ConfigError& e) {
      throw ConfigError(e.what());
    } catch (const std::invalid_argument& e) {
      throw ConfigError(e.what());
    }
    trajectory_file_ = p.text("trajectory_file");
    keyframes_file_ = p.text("keyframes_file");
    map_file_ = p.text("map_file");
    tracking_file_ = p.text("tracking_file");
    semantic_map_file_ = p.text("semantic_map_file");
    rejected_totals_.assign(system_->filters().names().size(), 0);
    use_frame_mask_ = p.flag("use_frame_mask");
    save_map_file_ = p.text("save_map_file");
    mode_ = o.mode;
    vocabulary_ = vocabulary;
    if (p.flag("relocalization")) {
      relocalizer_ = std::make_unique<BowRelocalizer>(*vocabulary_);
      system_->tracker().set_relocalizer(relocalizer_.get());
    }
    if (p.flag("loop_closing")) {
      LoopClosingOptions lo;
      lo.threaded = o.mapping_thread;
      lo.fix_scale = o.mode != SensorMode::kMonocular;
      lo.seed = o.tracking.seed;
      closer_ = std::make_unique<LoopCloser>(*vocabulary_, lo);
      system_->mapper().set_keyframe_consumer(closer_.get());
    }
    if (const std::string load = p.path("load_map_file"); !load.empty()) {
      if (!relocalizer_)
        throw ConfigError(context().node_name() +
                          ": load_map_file needs relocalization: true (the first frames "
                          "are relocalised in the loaded map)");
      const LoadedMap info = system_->load_map(load);  // DataError naming the file
      context().metric("loaded_map_keyframes", static_cast<double>(info.header.keyframes));
      context().metric("loaded_map_points", static_cast<double>(info.header.points));
      context().metric("loaded_map_ms", info.load_ms);
    }
  }

  Flow process(const Inputs& in, Outputs& out) override {
    const auto frame = in.get<Frame>("frames");
    const auto kinematics = in.get<CameraPose>("kinematics");
    FrameResult r;
    try {
      if (use_frame_mask_ || frame->mask.empty()) {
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
    rows_.push_back(r);
    return Flow::kContinue;
  }

  void finish(Outputs& out) override {
    auto& ctx = context();
    system_->finish();
    if (closer_) closer_->finish();
    const Trajectory trajectory = system_->trajectory();
    const Trajectory keyframes = system_->keyframe_trajectory();
    const std::vector<ExportedPoint> points = system_->map_points();
    const auto frame_poses = system_->frame_poses();
    const double t_end = rows_.empty() ? 0.0 : rows_.back().timestamp;

    write_tum(ctx.artifact_path(trajectory_file_), frame_poses);
    std::vector<std::pair<double, std::optional<Eigen::Isometry3d>>> kf_poses;
    for (const StampedPose& s : keyframes.poses) kf_poses.emplace_back(s.timestamp, s.T_world_camera);
    write_tum(ctx.artifact_path(keyframes_file_), kf_poses);
    write_map_ply(ctx.artifact_path(map_file_).string(), points);
    write_csv(ctx.artifact_path(tracking_file_));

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
    map.timestamp = t_end;
    map.points = cloud;
    map.has_normals = true;
    // The semantic map: every point labelled when the frames had labels.
    const bool labelled = !points.empty() && std::all_of(points.begin(), points.end(),
                                                         [](const ExportedPoint& e) { return e.label >= 0; });
    if (labelled) {
      map.labels.reserve(points.size());
      std::map<int, int> per_label;
      for (const ExportedPoint& e : points) {
        map.labels.push_back(static_cast<std::uint16_t>(std::min(e.label, 65535)));
        ++per_label[e.label];
      }
      if (!semantic_map_file_.empty()) write_semantic_map_ply(ctx.artifact_path(semantic_map_file_).string(), points);
      for (const auto& [label, n] : per_label)
        ctx.metric("semantic_map." + surgical_label_name(label), static_cast<double>(n));
    }
    out.emit("trajectory", trajectory, t_end);
    out.emit("keyframes", keyframes, t_end);
    {
      Trajectory measured;
      std::lock_guard<std::mutex> lock(system_->map().mutex());
      for (const TrajectoryRecord& r : system_->tracker().records())
        if (r.has_kinematics) measured.poses.push_back({r.timestamp, r.kinematic_T_world_camera});
      out.emit("measured", std::move(measured), t_end);
    }
    out.emit("map", std::move(map), t_end);

    // Metrics.
    std::vector<double> times, filter_times;
    std::size_t after_init = 0, tracked_after_init = 0, tracked = 0, lost = 0;
    bool initialized = false;
    int rejected_mask = 0;
    for (const FrameResult& r : rows_) {
      times.push_back(r.time_ms);
      filter_times.push_back(r.filter_ms);
      initialized = initialized || r.initialized_here;
      if (initialized) {
        ++after_init;
        if (r.valid) ++tracked_after_init;
      }
      if (r.valid) ++tracked;
      if (r.state == TrackingState::kLost) ++lost;
      rejected_mask += r.rejected_mask;
      for (std::size_t k = 0; k < r.rejected_by_filter.size() && k < rejected_totals_.size(); ++k)
        rejected_totals_[k] += r.rejected_by_filter[k];
    }
    if (!times.empty()) {
      ctx.metric("track_ms_median", percentile(times, 0.5));
      ctx.metric("track_ms_p95", percentile(times, 0.95));
    }
    if (!system_->filters().names().empty() && !filter_times.empty()) {
      ctx.metric("filter_ms_median", percentile(filter_times, 0.5));
      ctx.metric("filter_ms_p95", percentile(filter_times, 0.95));
    }
    ctx.metric("frames", static_cast<double>(rows_.size()));
    ctx.metric("lost_frames", static_cast<double>(lost));
    ctx.metric("tracked_fraction",
               after_init > 0 ? static_cast<double>(tracked_after_init) / static_cast<double>(after_init) : 0.0);
    // A late initialisation is invisible in tracked_fraction: these count it.
    ctx.metric("frames_before_initialization", static_cast<double>(rows_.size() - after_init));
    ctx.metric("tracked_fraction_all",
               rows_.empty() ? 0.0 : static_cast<double>(tracked) / static_cast<double>(rows_.size()));
    ctx.metric("keyframes", static_cast<double>(system_->num_keyframes()));
    ctx.metric("map_points", static_cast<double>(system_->num_points()));
    ctx.metric("scale", system_->scale());
    ctx.metric("scale_initial", system_->initial_scale());
    ctx.metric("initializations", static_cast<double>(system_->initializations()));
    const LocalMappingStats m = system_->mapping_stats();
    ctx.metric("local_ba_runs", static_cast<double>(m.local_ba_runs));
    ctx.metric("local_ba_ms_mean",
               m.local_ba_runs > 0 ? m.local_ba_ms_total / static_cast<double>(m.local_ba_runs) : 0);
    ctx.metric("keyframes_created", static_cast<double>(m.keyframes));
    ctx.metric("keyframes_culled", static_cast<double>(m.keyframes_culled));
    ctx.metric("rejected_mask", static_cast<double>(rejected_mask));
    for (std::size_t k = 0; k < rejected_totals_.size(); ++k)
      ctx.metric("rejected." + system_->filters().names()[k], static_cast<double>(rejected_totals_[k]));
    const FeatureFilterStack& stack = system_->filters();
    for (const FilterCount& c : stack.counts())
      if (stack.frames() > 0) ctx.metric("filter_ms_mean." + c.name, c.ms / static_cast<double>(stack.frames()));
    if (!stack.empty()) {
      // Frames whose verdict would have removed most features or the pose's support (filter_stack.hpp).
      ctx.metric("filter_degraded_frames",
                 static_cast<double>(stack.semantic_only_frames() + stack.overruled_frames()));
      ctx.metric("filter_semantic_only_frames", static_cast<double>(stack.semantic_only_frames()));
      ctx.metric("filter_overruled_frames", static_cast<double>(stack.overruled_frames()));
      ctx.metric("filter_kept_by_degradation", static_cast<double>(stack.kept_by_degradation()));
    }
    if (relocalizer_) {
      const RelocalizationStats rs = relocalizer_->stats();
      ctx.metric("relocalization_attempts", static_cast<double>(rs.attempts));
      ctx.metric("relocalizations", static_cast<double>(rs.successes));
    }
    if (closer_) {
      const LoopClosingStats ls = closer_->stats();
      ctx.metric("loops_closed", static_cast<double>(ls.loops.size()));
      ctx.metric("global_ba_runs", static_cast<double>(ls.global_ba_runs));
      for (const LoopClosure& c : ls.loops) {
        char line[200];
        std::snprintf(line, sizeof line,
                      "loop closed at t = %.3f s: keyframe %llu with %llu, correction %.2f mm %.2f deg", c.timestamp,
                      static_cast<unsigned long long>(c.keyframe_id),
                      static_cast<unsigned long long>(c.loop_keyframe_id), c.translation_m * 1000, c.rotation_deg);
        ctx.info(line);
      }
    }
    report_breathing();
    if (!save_map_file_.empty() && system_->num_keyframes() > 0) {
      const MapFileHeader h = save_map(ctx.artifact_path(save_map_file_).string(), system_->map(), mode_, *vocabulary_);
      ctx.metric("saved_map_bytes", static_cast<double>(h.bytes));
    }
    if (!initialized) ctx.warn("the map was never initialised: no pose was estimated");
    char summary[200];
    std::snprintf(summary, sizeof summary, "%zu frames, %zu tracked after initialisation, %zu keyframes, %zu points",
                  rows_.size(), tracked_after_init, system_->num_keyframes(), system_->num_points());
    ctx.info(summary);
  }

 private:
  static void write_tum(const fs::path& path,
                        const std::vector<std::pair<double, std::optional<Eigen::Isometry3d>>>& poses) {
    AtomicFile f(path);
    f.stream() << "# timestamp tx ty tz qx qy qz qw (T_world_camera); untracked frames: '# timestamp lost'\n";
    f.stream() << std::setprecision(9) << std::fixed;
    for (const auto& [t, T] : poses) {
      if (!T) {
        f.stream() << "# " << t << " lost\n";
        continue;
      }
      const Eigen::Quaterniond q(T->linear());
      const Eigen::Vector3d p = T->translation();
      f.stream() << t << ' ' << p.x() << ' ' << p.y() << ' ' << p.z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z()
                 << ' ' << q.w() << '\n';
    }
    f.commit();
  }

  void write_csv(const fs::path& path) const {
    AtomicFile f(path);
    f.stream() << "frame,timestamp,state,features,matches,inliers,keyframe,rejected_mask";
    for (const std::string& n : system_->filters().names()) f.stream() << ",rejected_" << n;
    f.stream() << ",time_ms,filter_ms\n" << std::setprecision(6) << std::fixed;
    for (const FrameResult& r : rows_) {
      f.stream() << r.index << ',' << r.timestamp << ',' << to_string(r.state) << ',' << r.features << ',' << r.matches
                 << ',' << r.inliers << ',' << (r.keyframe ? 1 : 0) << ',' << r.rejected_mask;
      for (std::size_t k = 0; k < rejected_totals_.size(); ++k)
        f.stream() << ',' << (k < r.rejected_by_filter.size() ? r.rejected_by_filter[k] : 0);
      f.stream() << ',' << r.time_ms << ',' << r.filter_ms << '\n';
    }
    f.commit();
  }

  // Declared before system_ so that they outlive it (its tracker and mapper call them).
  std::shared_ptr<const BowVocabulary> vocabulary_;
  std::unique_ptr<BowRelocalizer> relocalizer_;
  std::unique_ptr<LoopCloser> closer_;
  std::unique_ptr<SlamSystem> system_;
  SensorMode mode_ = SensorMode::kMonocular;
  bool use_frame_mask_ = true;
  std::string save_map_file_;
  std::string breathing_model_file_, breathing_plot_file_;
  std::string semantic_map_file_;

  // The breathing model's figures and files (when enabled).
  void report_breathing() {
    auto& ctx = context();
    std::lock_guard<std::mutex> lock(system_->map().mutex());
    const BreathingCompensator* b = system_->tracker().breathing();
    if (!b) return;
    const BreathingModel& m = b->model();
    const BreathingCompensationReport& r = b->report();
    ctx.metric("breathing_fits", static_cast<double>(r.fits));
    ctx.metric("breathing_fit_ms_total", r.fit_ms_total);
    ctx.metric("breathing_first_fit_s", r.first_fit_time_s);
    ctx.metric("breathing_compensated_points", static_cast<double>(r.compensated_points));
    ctx.metric("breathing_world_shift_first_m", r.first_world_shift_m);
    ctx.metric("breathing_world_shift_last_m", r.world_shift_m);
    ctx.metric("breathing_refined_frames", static_cast<double>(system_->tracker().breathing_refined_frames()));
    for (const std::string& line : r.log) ctx.info("breathing model fit at " + line);
    if (!m.valid) {
      ctx.warn("breathing_model: no breathing model was fitted (" +
               (r.attempts == 0 ? std::string("the tracks never spanned breathing_fit_after_s") : m.reason) +
               "): the tissue was tracked as static");
      return;
    }
    std::vector<double> amplitudes;
    for (const BreathingPoint& p : m.points)
      if (p.breathing) amplitudes.push_back(p.amplitude);
    ctx.metric("breathing_rate_per_minute", m.rate_per_minute());
    ctx.metric("breathing_points", static_cast<double>(m.breathing_points));
    if (!amplitudes.empty()) ctx.metric("breathing_amplitude_median_m", percentile(amplitudes, 0.5));
    ctx.metric("breathing_residual_rms_m", m.residual_rms_3d);
    ctx.metric("breathing_static_rms_m", m.static_rms_3d);
    try {
      if (!breathing_model_file_.empty()) write_breathing_model(ctx.artifact_path(breathing_model_file_).string(), m);
      if (!breathing_plot_file_.empty())
        write_breathing_plot(ctx.artifact_path(breathing_plot_file_).string(), m,
                             b->tracks(system_->tracker().scale()));
    } catch (const std::runtime_error& e) {
      throw DataError(ctx.artifact_path(breathing_model_file_).string(), e.what());
    }
  }
  std::vector<FrameResult> rows_;
  std::vector<long long> rejected_totals_;
  std::string trajectory_file_, keyframes_file_, map_file_, tracking_file_;
};

}  // namespace
}  // namespace mspipe::slam

MSPIPE_STAGE(mspipe::slam::OrbSlamStage)
