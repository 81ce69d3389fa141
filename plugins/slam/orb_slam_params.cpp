#include "orb_slam_params.hpp"

namespace mspipe::slam {

void bind(OptionBinder& b, OrbSlamSettings& s) {
  SlamOptions& o = s.slam;
  b.choice("mode", o.mode,
           {{"monocular", SensorMode::kMonocular}, {"stereo", SensorMode::kStereo}, {"rgbd", SensorMode::kRgbd}})
      .help("sensor");
  b.path("vocabulary", s.vocabulary).help("bag-of-words vocabulary (.msvoc); '': the built-in one");
  b.integer("features", o.extractor.num_features).range(50, 20000).help("ORB features per image");
  b.integer("init_features", o.init_num_features)
      .range(0, 20000)
      .help(
          "features per image until the map exists; 0: 2 x 'features' for monocular (ORB-SLAM), 'features' for "
          "stereo/RGB-D");
  b.real("scale_factor", o.extractor.scale_factor).greater_than(1).max(2).help("pyramid scale between levels");
  b.integer("levels", o.extractor.num_levels).range(1, 16).help("pyramid levels");
  b.integer("fast_threshold", o.extractor.fast_threshold).range(1, 255).help("FAST threshold tried first");
  b.integer("min_fast_threshold", o.extractor.min_fast_threshold).range(1, 255).help("FAST fallback threshold");
  TrackingOptions& t = o.tracking;
  b.real("homography_ratio", t.homography_ratio)
      .greater_than(0)
      .max(0.999)
      .help("monocular initialisation: homography when S_H/(S_H+S_F) is above (thesis eq. 6.2)");
  b.real("init_min_parallax_deg", t.init_min_parallax_deg).range(0, 30).unit("deg").help("monocular initialisation");
  b.integer("init_min_matches", t.init_min_matches).range(8, 10000).help("monocular initialisation");
  b.integer("init_max_octave", t.init_max_octave)
      .range(0, 31)
      .help(
          "monocular initialisation: when level 0 gives fewer than init_min_matches, pyramid levels 0 to this "
          "are matched between the views (0: level 0 only, as ORB-SLAM2)");
  b.integer("init_backfill_frames", t.init_backfill_frames)
      .min(0)
      .help(
          "monocular: frames seen before the map exists (at most this many) tracked against it once it does; "
          "their poses join the final trajectory, not the poses output while tracking (0: none, as ORB-SLAM)");
  b.integer("init_max_motions", t.init_max_motions)
      .range(1, 5)
      .help(
          "monocular initialisation: rigid motions separated between the views; the tissue's is chosen by the "
          "arm's poses (kinematics), else by its spread over the view (1: one H/F RANSAC, as ORB-SLAM2)");
  b.real("rgbd_baseline_m", o.rgbd_baseline_m)
      .greater_than(0)
      .max(10)
      .unit("m")
      .help("RGB-D: virtual baseline for the depth's weight (bf = baseline x fx)");
  b.real("close_depth_baselines", o.close_depth_baselines)
      .greater_than(0)
      .help("stereo/RGB-D: depth (in baselines) below which a point is close");
  b.integer("max_frames_between_keyframes", t.max_frames_between_keyframes)
      .range(1, 100000)
      .help("insert a keyframe at least this often (ORB-SLAM: the frame rate)");
  b.real("keyframe_min_shift_px", t.keyframe_min_shift_px)
      .min(0)
      .unit("px")
      .help(
          "a keyframe also needs the view to have changed: the median image motion of the points shared with "
          "the reference keyframe at least this (0: ORB-SLAM's test alone)");
  b.real("occluder_depth_ratio", t.occluder_depth_ratio)
      .min(0)
      .help(
          "stereo/RGB-D: a feature nearer than this share of the depth at which the local map's points project "
          "around it is rejected (an occluder in front of the known surface, e.g. an instrument at the lens: no "
          "point, keyframe or match from it); below 1; 0: off");
  b.real("keyframe_lost_ratio", t.keyframe_lost_ratio)
      .greater_than(0)
      .max(1)
      .help("monocular: ... unless fewer than this share of the reference keyframe's points are tracked");
  b.real("motion_model_max_gap_s", t.motion_model_max_gap_s)
      .greater_than(0)
      .unit("s")
      .help(
          "a longer gap between frames (dropped frames, 1-2 Hz) does not trust the constant-velocity model: "
          "the last pose searched twice as wide, the reference keyframe, then relocalisation, before the frame "
          "counts as lost");
  b.real("new_map_after_lost_s", t.new_map_after_lost_s)
      .unit("s")
      .help(
          "lost this long with relocalisation failing: a new map beside the old ones, merged with them when "
          "loop closing sees a place of both (ORB-SLAM3's Atlas); negative: never (stay lost, ORB-SLAM2)");
  b.flag("kinematic_refinement", t.kinematic_refinement)
      .help("monocular + kinematics: refine eq. 6.3's scale with every tracked frame");
  b.flag("parallel", o.mapping_thread)
      .help(
          "local mapping in its own thread; false: inline after each keyframe (deterministic, for reproducible "
          "runs; the stage cannot see --sequential)");
  b.integer("seed", t.seed).min(0).help("RANSAC seed");
  b.flag("relocalization", o.relocalization)
      .help("when tracking is lost: vocabulary candidates, PnP RANSAC, pose optimisation");
  b.flag("loop_closing", o.loop_closing)
      .help("loop detection, Sim(3) (monocular) / SE(3) correction, pose graph and global BA");
  b.flag("use_frame_mask", s.use_frame_mask)
      .help(
          "skip features on the frames' mask (e.g. segmentation.labels_to_mask); false: ignore the mask, e.g. "
          "the synthetic scene's ground-truth instrument mask in a no-filter baseline");
  BreathingCompensationOptions& breathing = t.breathing;
  b.flag("breathing_model", breathing.enabled)
      .help(
          "fit the breathing-motion model (thesis eq. 7.1) to the tracked points' measured motion (needs "
          "kinematics; monocular: to their rays from the arm's poses) and track and map with every point where it "
          "is at the frame's time");
  b.real("breathing_fit_after_s", breathing.fit_after_s)
      .greater_than(0)
      .unit("s")
      .help("breathing_model: first fit once the tracks span this long (>= 1 breathing cycle)");
  b.real("breathing_refit_every_s", breathing.refit_every_s)
      .greater_than(0)
      .unit("s")
      .help("breathing_model: refit with all samples this often");
  b.flag("breathing_monocular_experimental", s.breathing_monocular_experimental)
      .help(
          "breathing_model in monocular mode (fitted to rays from the arm's poses) is refused unless this is set: "
          "on the realistic scene at 2 mm of breathing the arm's drifting bias made tracking diverge");
  b.artifact("breathing_model_file", s.breathing_model_file)
      .help("artifact (breathing_model): rate, and each point's centre, direction, amplitude, phase");
  b.artifact("breathing_plot_file", s.breathing_plot_file)
      .help("artifact (breathing_model): measured against fitted motion of a few points (Fig. 7.1c)");
  b.path("load_map_file", s.load_map_file)
      .help(
          "a .msmap file (save_map_file of an earlier run) to localise in instead of starting an empty map; "
          "needs relocalization");
  b.flag("load_map_motions", s.load_map_motions)
      .help(
          "keep the breathing motions saved in load_map_file: their phases are on the saving run's clock, so only "
          "for a replay of that recording; false: the loaded points start static at their rest positions");
  b.artifact("save_map_file", s.save_map_file)
      .help("artifact: the map as a .msmap file a later run can localise in ('': not saved)");
  b.artifact("trajectory_file", s.trajectory_file).help("artifact: every frame (TUM)");
  b.artifact("keyframes_file", s.keyframes_file).help("artifact: keyframes (TUM)");
  b.artifact("map_file", s.map_file).help("artifact: the map (PLY)");
  b.artifact("tracking_file", s.tracking_file).help("artifact: per-frame state and counts");
  b.artifact("semantic_map_file", s.semantic_map_file)
      .help(
          "artifact when the frames carry labels: the map points with their most frequent label, coloured by "
          "Table 7.1 (thesis Fig. 7.8); the 'map' output then carries the labels too");
  FilterStackOptions::bind(b, o.filters);
  // Derived, not a parameter: the samples kept cover at least the first fit.
  if (b.is_reading()) breathing.history_s = std::max(breathing.history_s, breathing.fit_after_s);
}

}  // namespace mspipe::slam
