// The SLAM map: map points, keyframes with their covisibility graph and
// spanning tree, and the Map that owns them (ORB-SLAM's structure).
//
// Ownership: entities are shared_ptrs. The Map holds every live entity;
// keyframes hold their map points, points their observing keyframes,
// keyframes their covisible neighbours, parent and children. These cycles are
// broken when an entity is erased (Map::erase_point / erase_keyframe) and by
// Map::clear(); an erased ("bad") entity stays valid as long as someone still
// holds it (a frame being tracked), so no pointer ever dangles.
//
// Thread safety: one lock, Map::mutex(), guards the mutable state of the Map
// and of every entity in it. Tracking holds it while it tracks a frame, local
// mapping while it changes the map (it releases it while Ceres solves a BA on a
// copy). Immutable members (ids, a keyframe's features) need no lock.
//
// Determinism: every container that is iterated is ordered by id, never by
// address, so sequential runs are reproducible.
//
// Serialisable state: ids, poses, positions, descriptors, observations,
// covisibility weights (recomputable), spanning-tree parents and loop edges;
// KeyFrame and MapPoint have constructors taking exactly that state, and
// Map::reserve_ids() sets the id counters after loading.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <unordered_map>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "breathing/point_motion.hpp"
#include "geometry/sim3.hpp"
#include "place_recognition/keyframe_database.hpp"
#include "tracking/slam_frame.hpp"

namespace mspipe::slam {

inline constexpr std::uint64_t kNoId = std::numeric_limits<std::uint64_t>::max();
/// A keyframe's map before it joins one (Map::add_keyframe gives it the active map).
inline constexpr std::uint32_t kNoMap = std::numeric_limits<std::uint32_t>::max();

/// A 3D point of the map with the keyframes that observe it.
class MapPoint {
 public:
  struct Observation {
    KeyFramePtr keyframe;
    int index = -1;  ///< feature index in that keyframe
  };

  MapPoint(std::uint64_t id, const Eigen::Vector3d& position, const KeyFramePtr& reference,
           std::uint64_t first_frame_id);

  const std::uint64_t id;
  const std::uint64_t first_keyframe_id;
  const std::uint64_t first_frame_id;

  // --- state (hold Map::mutex()) ----------------------------------------
  Eigen::Vector3d position;  ///< the rest position when it has a motion
  /// Its periodic (breathing) motion once the breathing model is fitted; null: static.
  PointMotionPtr motion;
  /// Where it is at time t (s): position plus its motion's displacement.
  Eigen::Vector3d position_at(double t) const {
    return motion ? Eigen::Vector3d(position + motion->offset(t)) : position;
  }
  /// Moves it with a correction of the world p -> S p (loop closing, global
  /// BA): its rest position, and its motion's direction and size with it.
  void move_with(const Sim3& S) {
    position = S * position;
    if (motion) motion = std::make_shared<const PointMotion>(motion->transformed(S));
  }
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< mean unit viewing direction (point minus camera)
  cv::Mat descriptor;                                ///< 1 x 32: the observation closest to all others
  float min_distance = 0.0f, max_distance = 0.0f;    ///< scale-invariance range (m)
  cv::Vec3b colour{128, 128, 128};                   ///< BGR where it was first observed
  KeyFramePtr reference;                             ///< keyframe it was created from (or another observer)
  MapPointPtr replaced_by;                           ///< set when fused into another point
  /// The map of the Atlas it belongs to (Map::add_point: its reference
  /// keyframe's, else the active map).
  std::uint32_t map_id = 0;

  const std::map<std::uint64_t, Observation>& observations() const { return observations_; }
  /// Observation count; a stereo/RGB-D observation counts twice (ORB-SLAM).
  int num_observations() const { return num_obs_; }
  bool observed_by(std::uint64_t keyframe_id) const { return observations_.count(keyframe_id) > 0; }
  /// Feature index in that keyframe, -1 when it does not observe this point.
  int index_in(std::uint64_t keyframe_id) const;
  bool bad() const { return bad_; }
  /// The class id its observations' features carry most often (ties: the
  /// smaller id); -1 when no observing keyframe has labels.
  int label() const;

  /// Tracking statistics: frames in whose frustum it was, and that matched it.
  int visible = 1, found = 1;
  double found_ratio() const { return static_cast<double>(found) / visible; }

  /// Recomputes `descriptor` (median-distance observation), `normal` and the
  /// scale-invariance distances from the current observations.
  void update_descriptor();
  void update_normal_and_depth(const ScalePyramid& pyramid);
  /// The pyramid level at which it should appear at `distance`.
  int predict_level(double distance, const ScalePyramid& pyramid) const;

  // Per-operation marks so that loops over overlapping sets visit each point
  // once (ids of the frame/keyframe of the operation; kNoId: none).
  std::uint64_t track_reference_for_frame = kNoId;
  std::uint64_t last_seen_frame = kNoId;
  std::uint64_t ba_local_for_keyframe = kNoId;
  std::uint64_t fuse_candidate_for_keyframe = kNoId;
  // For loop closing and global BA.
  std::uint64_t loop_point_for_keyframe = kNoId;
  std::uint64_t corrected_by_keyframe = kNoId;
  std::uint64_t corrected_reference = kNoId;
  std::uint64_t ba_global_for_keyframe = kNoId;
  Eigen::Vector3d position_gba = Eigen::Vector3d::Zero();

 private:
  friend class Map;
  std::map<std::uint64_t, Observation> observations_;
  int num_obs_ = 0;
  bool bad_ = false;
};

/// A frame kept in the map: its features (copied from the frame), its pose,
/// its map points and its place in the covisibility graph and spanning tree.
class KeyFrame : public std::enable_shared_from_this<KeyFrame> {
 public:
  /// From a tracked frame (features, pose, matched map points).
  KeyFrame(std::uint64_t id, const SlamFrame& frame);
  /// From saved state (map loading); `points` are attached by the loader.
  KeyFrame(std::uint64_t id, std::uint64_t frame_id, double timestamp, std::shared_ptr<const SlamCamera> camera,
           std::shared_ptr<const ScalePyramid> pyramid, FeatureSet features, const Eigen::Isometry3d& T_cw);

  const std::uint64_t id;
  const std::uint64_t frame_id;
  const double timestamp;
  const std::shared_ptr<const SlamCamera> camera;
  const std::shared_ptr<const ScalePyramid> pyramid;
  /// Immutable once the keyframe is in the map (BoW is computed before insertion).
  FeatureSet features;

  // --- state (hold Map::mutex()) ----------------------------------------
  const Eigen::Isometry3d& T_cw() const { return T_cw_; }
  Eigen::Isometry3d T_wc() const { return T_cw_.inverse(); }
  Eigen::Vector3d center() const { return center_; }
  void set_pose(const Eigen::Isometry3d& T_cw);

  std::vector<MapPointPtr> points;  ///< per feature: its map point or null
  /// Live points observed by at least `min_observations` keyframes.
  int tracked_points(int min_observations) const;
  /// Live points, no duplicates, ascending id.
  std::vector<MapPointPtr> live_points() const;
  /// The q-quantile (2: median) of its points' depths; -1 without points.
  double scene_depth_quantile(double q) const;
  /// World position of feature i from its depth; false when it has none.
  bool unproject(int i, Eigen::Vector3d* X_w) const;

  // Covisibility graph: keyframes sharing points, weighted by the number shared.
  /// Recomputes this keyframe's edges from its points' observations (edges with
  /// weight >= 15, or the single best when none is) and links the spanning tree
  /// on the first call (parent: the best covisible).
  void update_connections();
  void add_connection(const KeyFramePtr& other, int weight);
  void erase_connection(std::uint64_t other_id);
  int weight(std::uint64_t other_id) const;
  /// All neighbours, highest weight first (ties: lower id first).
  const std::vector<KeyFramePtr>& covisibles() const { return ordered_; }
  std::vector<KeyFramePtr> best_covisibles(std::size_t n) const;
  std::vector<KeyFramePtr> covisibles_with_weight(int min_weight) const;
  const std::map<std::uint64_t, std::pair<KeyFramePtr, int>>& connections() const { return connections_; }

  // Spanning tree.
  const KeyFramePtr& parent() const { return parent_; }
  const std::map<std::uint64_t, KeyFramePtr>& children() const { return children_; }
  void set_parent(const KeyFramePtr& parent);  ///< also registers this as the parent's child
  void add_child(const KeyFramePtr& child) { children_[child->id] = child; }
  void erase_child(std::uint64_t child_id) { children_.erase(child_id); }
  /// Loop edges (added by loop closing, never culled).
  std::map<std::uint64_t, KeyFramePtr> loop_edges;

  bool bad() const { return bad_; }
  /// The first keyframe of a map (or of a re-initialisation): never culled, no parent.
  bool origin = false;
  /// Protected from culling while a loop closure works with it.
  bool not_erase = false;
  /// Set when culled: its pose relative to its parent, so trajectories that
  /// reference it stay valid (T_c_parent).
  Eigen::Isometry3d T_c_parent = Eigen::Isometry3d::Identity();

  /// The map of the Atlas it belongs to: set when it is made (tracking: the
  /// active map, so that its points and a later insertion by local mapping
  /// agree), else by Map::add_keyframe to the active map; Map::merge_map relabels.
  std::uint32_t map_id = kNoMap;

  /// The robot's measured pose of this view, when kinematics are connected.
  bool has_kinematics = false;
  Eigen::Isometry3d kinematic_T_world_camera = Eigen::Isometry3d::Identity();

  // Per-operation marks (see MapPoint).
  std::uint64_t track_reference_for_frame = kNoId;
  std::uint64_t fuse_target_for_keyframe = kNoId;
  std::uint64_t ba_local_for_keyframe = kNoId;
  std::uint64_t ba_fixed_for_keyframe = kNoId;
  std::uint64_t reloc_query = kNoId;
  std::uint64_t loop_query = kNoId;
  std::uint64_t ba_global_for_keyframe = kNoId;

 private:
  friend class Map;
  void order_connections();
  Eigen::Isometry3d T_cw_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d center_ = Eigen::Vector3d::Zero();
  std::map<std::uint64_t, std::pair<KeyFramePtr, int>> connections_;
  std::vector<KeyFramePtr> ordered_;
  KeyFramePtr parent_;
  std::map<std::uint64_t, KeyFramePtr> children_;
  bool first_connection_ = true;
  bool bad_ = false;
};

/// One merge of two maps of the Atlas: `from`'s keyframes and points moved by
/// p -> S p into `into`'s world and relabelled.
struct MapMerge {
  std::uint32_t from = 0, into = 0;
  Sim3 S;
};

/// Owns the keyframes and points of the maps of one Atlas (ORB-SLAM3) and
/// performs every operation that touches several entities. Tracking works in
/// the active map; a tracker lost for good starts a new one beside the old
/// ones (start_new_map), place recognition searches them all, and a place
/// seen in two maps merges them (merge_map). Entities of different maps share
/// no observation, covisibility or spanning-tree link until then.
class Map {
 public:
  Map() = default;
  Map(const Map&) = delete;
  Map& operator=(const Map&) = delete;
  ~Map() { clear(); }

  /// The lock over the map and all its entities (see the file comment).
  std::mutex& mutex() const { return mutex_; }

  std::uint64_t new_keyframe_id() { return next_keyframe_id_++; }
  std::uint64_t new_point_id() { return next_point_id_++; }
  /// After loading: ids from these on are free.
  void reserve_ids(std::uint64_t next_keyframe_id, std::uint64_t next_point_id);

  void add_keyframe(const KeyFramePtr& keyframe);
  void add_point(const MapPointPtr& point);

  /// Adds the observation point <- keyframe.features[index] on both sides.
  void add_observation(const MapPointPtr& point, const KeyFramePtr& keyframe, int index);
  /// Removes that keyframe's observation of the point; a point left with two
  /// or fewer observations is erased (ORB-SLAM).
  void erase_observation(const MapPointPtr& point, const KeyFrame& keyframe);
  /// Marks the point bad and detaches it from every keyframe and the map.
  void erase_point(const MapPointPtr& point);
  /// Replaces `old_point` by `by` in every keyframe observing it (fusion).
  void replace_point(const MapPointPtr& old_point, const MapPointPtr& by);
  /// Culls a keyframe (ORB-SLAM's SetBadFlag): detaches its observations and
  /// connections, gives its children new parents among their covisibles, keeps
  /// its pose relative to its parent. Refused (false) for the first keyframe
  /// and for keyframes marked not_erase.
  bool erase_keyframe(const KeyFramePtr& keyframe);
  /// How many keyframes erase_keyframe() has culled in this map's life.
  std::uint64_t keyframes_erased() const { return keyframes_erased_; }

  /// Live entities, ascending id.
  std::vector<KeyFramePtr> keyframes() const;
  std::vector<MapPointPtr> points() const;
  KeyFramePtr keyframe(std::uint64_t id) const;
  std::size_t num_keyframes() const { return keyframes_.size(); }
  std::size_t num_points() const { return points_.size(); }
  std::uint64_t max_keyframe_id() const { return max_keyframe_id_; }

  /// Applies p -> S p to every point and keyframe (and their gba copies), for
  /// a change of world frame or scale. Increments change_index().
  void transform(const Sim3& S);

  /// Applies p -> S p to the keyframes and points of one map of the Atlas
  /// (and the motion field when that map is the active one).
  void transform(const Sim3& S, std::uint32_t map_id);

  // --- the Atlas ---------------------------------------------------------
  /// The map new keyframes join (0 until start_new_map).
  std::uint32_t active_map() const { return active_map_; }
  /// Makes a new, empty map active; the others keep their keyframes and
  /// points, and stay in the database. Returns its id.
  std::uint32_t start_new_map();
  /// Makes an existing map active (relocalised into it).
  void set_active_map(std::uint32_t map_id) { active_map_ = map_id; }
  /// Ids of the maps that hold keyframes, ascending.
  std::vector<std::uint32_t> map_ids() const;
  std::size_t num_keyframes_in(std::uint32_t map_id) const;
  std::vector<KeyFramePtr> keyframes_in(std::uint32_t map_id) const;
  std::vector<MapPointPtr> points_in(std::uint32_t map_id) const;
  /// After `from` was moved into `into`'s world by `S` (loop closing's
  /// merge): relabels its keyframes and points, makes `into` active if
  /// `from` was, and logs the merge.
  void merge_map(std::uint32_t from, std::uint32_t into, const Sim3& S);
  /// Drops one map's keyframes and points and breaks their links (a young
  /// map lost at once); the other maps stay. Keyframes keep their last poses.
  void erase_map(std::uint32_t map_id);
  /// Maps that got keyframes after the first one (a map started but never
  /// initialised is not counted), and merges.
  std::uint32_t maps_created() const {
    return maps_with_keyframes_.empty() ? 0 : static_cast<std::uint32_t>(maps_with_keyframes_.size() - 1);
  }
  const std::vector<MapMerge>& merges() const { return merges_; }

  /// The fitted breathing model's points, from which points created later take
  /// their motion (null until a model is fitted). Hold the lock.
  const MotionFieldPtr& motion_field() const { return motion_field_; }
  /// Installs a fitted model: the field and the listed points' motions and
  /// rest positions (others keep theirs). Increments change_index().
  void set_motion(MotionFieldPtr field, const std::vector<std::pair<MapPointPtr, Eigen::Vector3d>>& rest_positions,
                  const std::vector<PointMotionPtr>& motions);

  /// Place recognition over the keyframes (fed by local mapping).
  KeyframeDatabase& database() { return database_; }
  const KeyframeDatabase& database() const { return database_; }

  /// The keyframes each (re)initialisation started from.
  std::vector<KeyFramePtr> origins;
  /// Counts big changes (loop closures, scale changes) for consumers of poses.
  std::uint64_t change_index() const { return change_index_; }
  void notify_big_change() { ++change_index_; }

  /// Drops every entity and breaks their links (frees everything nobody else holds).
  void clear();

 private:
  mutable std::mutex mutex_;
  std::map<std::uint64_t, KeyFramePtr> keyframes_;
  std::map<std::uint64_t, MapPointPtr> points_;
  KeyframeDatabase database_;
  std::atomic<std::uint64_t> next_keyframe_id_{0}, next_point_id_{0};
  std::uint64_t keyframes_erased_ = 0;
  std::uint64_t max_keyframe_id_ = 0;
  std::uint64_t change_index_ = 0;
  MotionFieldPtr motion_field_;
  void transform_where(const Sim3& S, const std::function<bool(std::uint32_t)>& in_map, bool with_motion_field);
  /// Drops an entity's links to others (breaks the shared_ptr cycles); its pose and position stay.
  static void break_links(KeyFrame& keyframe);
  static void break_links(MapPoint& point);

  std::uint32_t active_map_ = 0, next_map_id_ = 1;
  std::set<std::uint32_t> maps_with_keyframes_;
  std::vector<MapMerge> merges_;
};

}  // namespace mspipe::slam
