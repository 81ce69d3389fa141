// Tracking (ORB-SLAM's Tracking): initialises the map (monocular: two views by
// initialize_two_view, initial BA, metric scale from the robot's kinematics
// or median depth 1; stereo/RGB-D: the first frame's points), then tracks
// each frame against it: constant-velocity prediction and search by
// projection from the last frame (reference-keyframe BoW search as the
// fallback; after a motion too large for either, every descriptor of the
// reference keyframe and its covisibles matched and a PnP RANSAC pose, see
// frame_pose.hpp), the dynamic-feature filters, pose optimisation, local-map
// tracking, and the keyframe decision. When lost it calls the Relocalizer hook.
//
// Poses are T_camera_world. Every frame gets a record (its reference
// keyframe and its pose relative to it), so the final trajectory reflects
// later map corrections (local BA, scale refinement, loop closure).
#pragma once

#include <cstdint>
#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "breathing/breathing_compensation.hpp"
#include "dynamic/filter_stack.hpp"
#include "features/bow_vocabulary.hpp"
#include "mspipe/payloads/frame.hpp"
#include "tracking/local_mapping.hpp"
#include "tracking/map.hpp"
#include "tracking/slam_frame.hpp"
#include "tracking/slam_hooks.hpp"

namespace mspipe::slam {

enum class SensorMode { kMonocular, kStereo, kRgbd };
enum class TrackingState { kNotInitialized, kOk, kLost };
const char* to_string(TrackingState state);

struct TrackingOptions {
  SensorMode mode = SensorMode::kMonocular;
  // Monocular initialisation.
  double homography_ratio = 0.45;  ///< choose H when S_H/(S_H+S_F) above, in (0, 1) (thesis eq. 6.2)
  int init_min_features = 100;     ///< features needed in both initialisation views, >= 8
  int init_min_matches = 100;      ///< matches needed to try, >= 8
  int init_window_px = 100;        ///< search window between the views, > 0
  /// Pyramid levels matched between the views when level 0 alone (ORB-SLAM2)
  /// gives fewer than init_min_matches: 0 to this, >= 0 (0: level 0 only).
  /// A fallback only, because more levels mean more matches beside occluding
  /// instruments but worse maps when used always (docs/medical-slam.md,
  /// "Initialisation pyramid levels").
  int init_max_octave = 1;
  int init_ransac_iterations = 200;  ///< >= 1
  /// Rigid motions separated between the two views (multi_motion_initializer.hpp):
  /// the tissue's is chosen by the arm's poses, else by its spread over the
  /// view, beside instruments that move on their own; >= 1 (1: one H/F RANSAC).
  int init_max_motions = 3;
  double init_min_parallax_deg = 1.0;  ///< >= 0
  int init_min_triangulated = 50;      ///< >= 8
  int init_min_map_points = 100;       ///< points left after the initial BA, else restart, >= 8
  /// Monocular: frames seen before the map exists (at most this many, the
  /// newest) are tracked against it once the two-view initialisation
  /// succeeds, newest first, each from its successor's pose (moved by the
  /// arm's measured motion with kinematics). Their poses join the final
  /// trajectory, not the poses reported while tracking (a robot acting then
  /// had none). 0: none, as ORB-SLAM. >= 0.
  int init_backfill_frames = 60;
  // Stereo/RGB-D initialisation.
  int stereo_init_min_points = 100;  ///< features with depth in the first frame, >= 8
  // Keyframes.
  int max_frames_between_keyframes = 30;  ///< insert at least this often (the frame rate in ORB-SLAM), >= 1
  int min_frames_between_keyframes = 0;   ///< >= 0
  /// Besides ORB-SLAM's test (fewer than 90 % of the reference keyframe's
  /// points tracked, 75 % with depth) the view must have changed: the map
  /// points tracked in both moved by at least this many pixels (median) since
  /// the reference keyframe, or fewer than keyframe_lost_ratio of its points
  /// are tracked (with depth: of the most any frame tracked since it, as a
  /// depth keyframe also makes points of corners no later frame finds). A
  /// slowly moving endoscope otherwise makes a keyframe every second or third
  /// frame (tracking noise crosses the ratio; on the realistic scene's RGB-D
  /// every frame) and local mapping culls most of them. ORB-SLAM's close-point
  /// test still applies with depth. 0: ORB-SLAM's test alone. >= 0.
  double keyframe_min_shift_px = 16.0;
  double keyframe_lost_ratio = 0.8;  ///< see keyframe_min_shift_px, (0, 1]
  /// Stereo/RGB-D: a tracked frame's feature whose depth is below this share
  /// of the depth at which the local map's points project around it (median
  /// of its 40 px cell, 3 points or more) is rejected like a dynamic
  /// feature's: something now in front of the surface the map saw there is
  /// an occluder (an instrument passing the lens), not the static scene, and
  /// keyframes made points on it that tracking then followed. It makes no
  /// point, no keyframe (the close-point test) and no match. [0, 1); 0: off.
  double occluder_depth_ratio = 0.5;
  /// A longer gap between two frames (dropped frames, a 1-2 Hz stream) does
  /// not trust the constant-velocity model: the frame is searched from the
  /// last pose (not extrapolated) twice as wide, then against the reference
  /// keyframe (BoW matches), and when that fails too, relocalised before it
  /// counts as lost. > 0 (s).
  double motion_model_max_gap_s = 0.25;
  // Several maps (the Atlas, map.hpp).
  /// Lost this long (s of frame time) with every relocalisation failing, in a
  /// map of more than 5 keyframes: a new map starts beside it (a younger one
  /// is dropped at once, ORB-SLAM). Relocalisation into every map goes on
  /// while the new one initialises, and loop closing merges them when it sees
  /// a place of another. Negative: never; stay lost in the old map (ORB-SLAM2).
  double new_map_after_lost_s = 1.0;
  // Kinematics (monocular scale and world frame).
  bool kinematic_refinement = true;  ///< refine eq. 6.3's scale with all keyframes (kinematic_scale.hpp)
  double kinematic_noise_m = 0.001;  ///< per-axis position noise assumed when a pose has no covariance, > 0
  std::uint64_t seed = 0;            ///< RANSAC seeds
  /// The breathing model fitted while tracking and used by tracking and
  /// mapping (breathing_compensation.hpp); needs kinematics.
  BreathingCompensationOptions breathing;
  std::string validate() const;
};

/// What happened to one frame.
struct FrameTrackingInfo {
  std::uint64_t frame_id = 0;
  double timestamp = 0.0;
  TrackingState state = TrackingState::kNotInitialized;
  bool has_pose = false;
  Eigen::Isometry3d T_cw = Eigen::Isometry3d::Identity();
  int features = 0;       ///< extracted (after the mask)
  int matches = 0;        ///< map-point matches before pose optimisation (last frame or reference keyframe)
  int inliers = 0;        ///< map-point inliers after local-map tracking
  int rejected_mask = 0;  ///< features dropped by the frame's mask
  std::vector<int> rejected_by_filter;  ///< per configured filter
  bool keyframe = false;                ///< a keyframe was made from it
  bool initialized_here = false;        ///< the map was (re)initialised at this frame
  double mapping_ms = 0.0;              ///< time spent in inline local mapping for its keyframes
  /// Time spent on the dynamic-feature filters (their input, then every
  /// filter and the combination); part of the tracking time; 0 without filters.
  double filter_ms = 0.0;
};

/// One frame of the trajectory: its pose relative to its reference keyframe.
struct TrajectoryRecord {
  std::uint64_t frame_id = 0;
  double timestamp = 0.0;
  bool tracked = false;
  KeyFramePtr reference;
  Eigen::Isometry3d T_c_r = Eigen::Isometry3d::Identity();
  /// The Atlas map of its reference keyframe (followed through merges).
  std::uint32_t map_id = 0;
  /// The robot's measured pose of this frame, when kinematics are connected.
  bool has_kinematics = false;
  Eigen::Isometry3d kinematic_T_world_camera = Eigen::Isometry3d::Identity();
  /// With the breathing model: the frame's matched points and their pixels,
  /// kept so that the end of the run can re-estimate its pose with the final
  /// model (refine_poses_with_breathing_model), and the pose it gave.
  struct Match {
    MapPointPtr point;
    Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
    double right_u = 0.0, inv_sigma2 = 1.0;
  };
  std::vector<Match> matches;
  std::optional<Eigen::Isometry3d> refined_T_cw;
};

class Tracker {
 public:
  /// `mapper` runs the new keyframes; `filters` may be null or empty.
  Tracker(Map& map, const BowVocabulary& vocabulary, LocalMapper& mapper, FeatureFilterStack* filters,
          const TrackingOptions& options);
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  /// Tracks one frame. `kinematics`: the robot's T_world_camera for it (with
  /// its per-axis position std, 0: kinematic_noise_m). `source`: the input
  /// frame, passed to the feature filters (may be null). Call without the map lock.
  FrameTrackingInfo track(SlamFrame frame, const std::optional<Eigen::Isometry3d>& kinematics = std::nullopt,
                          double kinematic_sigma_m = 0.0, const Frame* source = nullptr);
  /// The per-axis rotation std (rad) of the next frames' `kinematics` (0: the
  /// breathing options' arm_rotation_sigma_deg); the monocular breathing fit
  /// corrects each frame's measured pose within it.
  void set_kinematic_rotation_sigma(double rad) { kinematic_rotation_sigma_ = rad > 0 ? rad : 0.0; }
  /// Re-estimates the monocular map's scale and world frame from every
  /// tracked frame's measured pose (done at each keyframe; call once more at
  /// the end). Call without the map lock.
  void refine_kinematic_alignment();
  /// With the breathing model (once fitted): re-estimates every tracked
  /// frame's pose from its kept matches with the final model's point
  /// positions at the frame's time (frames tracked before the first fit rode
  /// with the tissue). Returns the frames re-estimated. Call at the end,
  /// without the map lock.
  int refine_poses_with_breathing_model();
  /// What the last refine_poses_with_breathing_model() re-estimated.
  int breathing_refined_frames() const { return breathing_refined_frames_; }

  void set_relocalizer(Relocalizer* relocalizer) { relocalizer_ = relocalizer; }
  /// The map was filled from a map file before the first frame: start lost,
  /// so that the first frames are relocalised in it (a relocalizer must be
  /// set), with scale 1 (the file's map is already scaled) and no kinematic
  /// refinement (it would re-fit the loaded map's world frame to this run's
  /// few frames).
  void start_in_loaded_map();
  TrackingState state() const { return state_; }

  /// Every frame so far (hold the map lock while reading the poses through it).
  const std::vector<TrajectoryRecord>& records() const { return records_; }
  /// T_cw of a record from its reference keyframe's current pose (map lock held);
  /// nullopt when it was not tracked.
  std::optional<Eigen::Isometry3d> pose_of(const TrajectoryRecord& record) const;
  /// The maps that share the final trajectory's world: the map holding the
  /// most tracked frames, and with it every map that started at the arm's
  /// measured pose (kinematics put them all in the robot's world), dropped
  /// ones included. A frame, keyframe or point of another map has no pose in
  /// that world (until a merge). Map lock held; compute it once per export.
  std::set<std::uint32_t> final_world() const;
  /// Maps started after a loss (Map::maps_created) and merged (Map::merges).
  std::uint32_t maps_created() const { return map_.maps_created(); }
  /// Re-expresses every record whose reference keyframe was culled relative
  /// to that keyframe's first live ancestor (the same pose as pose_of()), so
  /// the culled keyframe can be freed. Map lock held.
  void rebase_records_on_live_keyframes();

  /// Scale applied to the SLAM's unit map: eq. 6.3 at initialisation, then the
  /// refinement (kinematics), or 1 / median depth (monocular, no kinematics),
  /// 1 for stereo/RGB-D. 0 before initialisation.
  double scale() const { return scale_; }
  double initial_scale() const { return initial_scale_; }
  /// Number of map (re)initialisations.
  int initializations() const { return initializations_; }
  /// Monocular initialisations whose map kept the features the filters had
  /// rejected (what they left was too small for a map; tracking.cpp).
  int filter_overruled_initializations() const { return filter_overruled_initializations_; }
  /// Relocalisations from the arm's pose (after the vocabulary's failed).
  int arm_relocalizations() const { return arm_relocalizations_; }
  /// Features rejected as in front of the known surface (occluder_depth_ratio).
  std::uint64_t occluder_features() const { return occluder_features_; }
  /// Frames from before the map that got a pose once it existed (init_backfill_frames).
  int backfilled_frames() const { return backfilled_frames_; }
  /// The breathing compensation (null when not enabled). Hold the map lock while reading it.
  const BreathingCompensator* breathing() const { return breathing_.get(); }

 private:
  struct InitialView;
  void monocular_initialization(const std::optional<Eigen::Isometry3d>& kinematics, double sigma,
                                std::vector<KeyFramePtr>& new_keyframes, FrameTrackingInfo& info);
  void stereo_initialization(const std::optional<Eigen::Isometry3d>& kinematics,
                             std::vector<KeyFramePtr>& new_keyframes, FrameTrackingInfo& info);
  bool create_initial_monocular_map(const std::vector<int>& matches, const std::vector<Eigen::Vector3d>& points,
                                    const Eigen::Isometry3d& T_21, const std::optional<Eigen::Isometry3d>& kinematics,
                                    double sigma, std::vector<KeyFramePtr>& new_keyframes);
  bool track_reference_keyframe(FrameTrackingInfo& info);
  bool track_reference_keyframe_by_pnp(FrameTrackingInfo& info);
  /// Median image motion since the reference keyframe of the map points
  /// tracked in both (undistorted pixels); infinite when none is shared.
  double view_shift_px() const;
  /// `long_gap` (motion_model_max_gap_s): from the last pose, not extrapolated, searched wider.
  bool track_with_motion_model(FrameTrackingInfo& info, bool long_gap);
  bool track_local_map(FrameTrackingInfo& info);
  /// Keeps the current (not yet initialised) monocular frame for the backfill.
  void remember_frame_before_map(const std::optional<Eigen::Isometry3d>& kinematics);
  /// Right after the monocular map is made from (first view, current frame):
  /// poses for the remembered frames, newest first (init_backfill_frames).
  void track_frames_before_map(const std::optional<Eigen::Isometry3d>& kinematics);
  /// The record's pose and matches from the current frame (tracked).
  void fill_record(TrajectoryRecord& r) const;
  void update_local_map();
  void search_local_points();
  /// Matches the local map's points projected into the current frame within
  /// `th` times the matcher's window (ProjectedPoint search).
  void search_local_points_within(double th);
  int optimize_current_pose();
  int discard_outliers();
  bool need_new_keyframe() const;
  KeyFramePtr create_new_keyframe(const std::optional<Eigen::Isometry3d>& kinematics);
  void update_last_frame();
  void replace_in_last_frame();
  /// Runs the dynamic-feature filters on the current frame; `previous` (may be
  /// null) is the frame whose features they match against.
  void run_filters(const SlamFrame* previous, FrameTrackingInfo& info);
  /// Stereo/RGB-D: rejects the current frame's features in front of the
  /// known surface (occluder_depth_ratio) and drops their matches.
  void mark_occluders();
  void refine_kinematic_alignment_locked();
  void apply_world_transform(const Sim3& S);
  /// Drops the active map (all of it when it is the only one) and starts over.
  void reset();
  /// Keeps the map and starts a new one beside it (new_map_after_lost_s).
  void start_new_map();
  /// Forgets what tracking knew of the active map (reset, start_new_map).
  void forget_active_map_state();
  /// Follows the merges loop closing made since the last frame: records of a
  /// merged map take its new id and scale.
  void follow_map_merges();
  /// Whether the map started at the arm's measured pose (its world is the robot's).
  bool map_in_robot_world(std::uint32_t map_id) const;
  std::set<std::uint32_t> robot_world_maps_;  // maps initialised at (or loaded with) the arm's pose
  void match_unassigned_to_previous(const SlamFrame& previous, std::vector<bool>& has,
                                    std::vector<Eigen::Vector2d>& px) const;

  Map& map_;
  const BowVocabulary& vocabulary_;
  LocalMapper& mapper_;
  FeatureFilterStack* filters_;
  TrackingOptions options_;
  Relocalizer* relocalizer_ = nullptr;

  TrackingState state_ = TrackingState::kNotInitialized;
  SlamFrame current_, last_;
  bool has_last_ = false;
  bool filters_ran_ = false;
  const Frame* source_ = nullptr;
  std::unique_ptr<InitialView> init_;
  Eigen::Isometry3d velocity_ = Eigen::Isometry3d::Identity();  // T_current_last
  bool has_velocity_ = false;
  KeyFramePtr reference_kf_, last_kf_;
  std::uint64_t last_kf_frame_id_ = 0;
  std::uint64_t last_reloc_frame_id_ = 0;
  bool relocalized_ = false;
  std::vector<KeyFramePtr> local_keyframes_;
  std::vector<MapPointPtr> local_points_;
  int matches_inliers_ = 0;
  int peak_inliers_since_keyframe_ = 0;  ///< most inliers of a frame since the last keyframe
  std::vector<TrajectoryRecord> records_;
  std::uint64_t records_rebased_at_erasures_ = 0;  // Map::keyframes_erased() at the last rebase
  double scale_ = 0.0, initial_scale_ = 0.0;
  double scale_relative_std_ = 0.0;  // of the current kinematic scale
  double kinematic_sigma_ = 0.001;
  double kinematic_rotation_sigma_ = 0.0;
  int initializations_ = 0;
  int filter_overruled_initializations_ = 0;
  int backfilled_frames_ = 0;
  std::uint64_t occluder_features_ = 0;
  int arm_relocalizations_ = 0;
  /// Monocular frames since the last map (features only: images released),
  /// with the arm's pose, for track_frames_before_map().
  struct FrameBeforeMap {
    SlamFrame frame;
    std::optional<Eigen::Isometry3d> kinematics;
  };
  std::deque<FrameBeforeMap> before_map_;
  std::unique_ptr<BreathingCompensator> breathing_;
  int breathing_refined_frames_ = 0;
  double lost_since_ = std::numeric_limits<double>::quiet_NaN();  // first lost frame's time, this loss
  /// What tracking keeps per map of the Atlas while another is active.
  struct MapScale {
    double scale = 0.0, initial_scale = 0.0, relative_std = 0.0;
  };
  std::map<std::uint32_t, MapScale> map_scales_;
  /// Relocalises the current frame in every map of the Atlas (vocabulary
  /// candidates), else, with kinematics, in the active map from the arm's
  /// pose; on success the map it was found in becomes active.
  bool relocalize_current(const std::optional<Eigen::Isometry3d>& kinematics);
  /// The arm's measured pose as the prior, in a map in the robot's world: the
  /// points of its keyframes nearest that pose, searched where it puts them.
  bool relocalize_from_arm(const Eigen::Isometry3d& T_world_camera);
  /// Makes `map_id` the active map (relocalised into it), with its scale.
  void switch_to_map(std::uint32_t map_id);
  std::size_t merges_followed_ = 0;  // Map::merges() already applied to the records
};

}  // namespace mspipe::slam
