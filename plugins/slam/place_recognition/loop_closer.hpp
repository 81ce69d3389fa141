// Loop closing (ORB-SLAM's LoopClosing) as a KeyframeConsumer of local
// mapping. For each new keyframe:
//
// - detection: place candidates (place_recognition.hpp) scoring at least the
//   lowest score between the keyframe and its covisibles, its covisibles
//   excluded; a candidate is accepted once its covisibility group (itself and
//   its neighbours) overlaps the groups of `consistency` consecutive
//   keyframes' candidates;
// - geometry: BoW matches between the map points of the two keyframes,
//   Sim(3) RANSAC (SE(3) with fix_scale, for stereo and RGB-D), guided
//   matching under that similarity, its refinement (sim3_refinement.hpp), and
//   a search by projection of the loop side's points (the candidate and its
//   covisibles) for enough matches;
// - a candidate in another map of the Atlas (map.hpp) merges the two: the
//   keyframe's whole map is moved by the similarity and relabelled, then
//   corrected as a loop; every later step works on the merged map;
// - correction: the keyframe and its covisibles are moved by the similarity
//   and their points with them, duplicated points are fused (the loop side
//   is kept), new covisibility links across the loop are found, and the
//   essential graph (spanning tree, covisibility edges of weight >=
//   essential_min_weight, loop edges, the new links) is optimised as a
//   Sim(3) or SE(3) pose graph with the loop keyframe fixed; every point
//   follows its reference keyframe;
// - then a global bundle adjustment on a copy of the map without the lock,
//   merged back: keyframes and points created meanwhile follow their spanning
//   tree parent / reference keyframe. It is dropped when the map changed
//   frame meanwhile (Map::change_index(), e.g. a kinematic rescale).
//
// Threaded (parallel runs), on_keyframe() queues and a worker thread does the
// work; inline, on_keyframe() does it before returning, so a sequential run
// is deterministic. Detection, geometry and correction hold Map::mutex()
// (tracking waits for them); the global BA's solve does not. Wiring:
//
//   LoopClosingOptions o;
//   o.threaded = parallel;
//   o.fix_scale = mode != SensorMode::kMonocular;
//   LoopCloser loops(vocabulary, o);
//   local_mapper.set_keyframe_consumer(&loops);
//   ... at the end: local_mapper.finish(); loops.finish();
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "features/bow_vocabulary.hpp"
#include "geometry/sim3.hpp"
#include "place_recognition/place_recognition.hpp"
#include "tracking/map.hpp"
#include "tracking/slam_hooks.hpp"

namespace mspipe::slam {

struct LoopClosingOptions {
  bool threaded = false;     ///< a worker thread (parallel runs); false: inline, deterministic
  bool fix_scale = false;    ///< SE(3) loops for stereo and RGB-D; false: Sim(3) (monocular)
  int consistency = 3;       ///< consecutive keyframes whose candidates must agree, >= 1
  int min_keyframes = 10;    ///< no detection in smaller maps, nor within this many keyframe ids of the last loop, >= 0
  int min_bow_matches = 20;  ///< BoW matches to a candidate needed for RANSAC, >= 3
  double bow_nn_ratio = 0.75;          ///< in (0, 1]
  int ransac_iterations = 300;         ///< >= 1
  int min_sim3_inliers = 20;           ///< of RANSAC and of the refinement, >= 3
  double guided_radius_px = 7.5;       ///< search by Sim(3), x level scale, > 0
  double refine_chi2 = 10.0;           ///< outlier bound of the refinement, > 0
  int min_loop_matches = 40;           ///< matches after the projection search to accept, >= min_sim3_inliers
  double projection_radius_px = 10.0;  ///< loop points into the keyframe, > 0
  double fuse_radius_px = 4.0;         ///< loop points into the corrected neighbourhood, > 0
  int essential_min_weight = 100;      ///< covisibility edges of the essential graph, >= 1
  int pose_graph_iterations = 20;      ///< >= 1
  bool global_ba = true;               ///< run a global BA after each loop
  int global_ba_iterations = 10;       ///< >= 1
  PlaceQueryOptions place;
  std::uint64_t seed = 0;  ///< Sim(3) RANSAC seed (combined with the keyframe ids)
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

/// One closed loop, or one merge of two maps of the Atlas (the keyframe's
/// map moved whole into the loop keyframe's world, then the same fusion,
/// essential graph and global BA).
struct LoopClosure {
  std::uint64_t keyframe_id = 0, loop_keyframe_id = 0;
  bool merged = false;
  std::uint32_t merged_from_map = 0;  ///< the keyframe's map before (== map_id for a loop)
  std::uint32_t map_id = 0;           ///< the loop keyframe's map
  double timestamp = 0.0;             ///< of the keyframe that closed it
  int sim3_inliers = 0;               ///< after the refinement
  int matches = 0;                    ///< after the projection search
  int fused = 0;                      ///< points fused or observations added
  double scale = 1.0;                 ///< of the correction at the keyframe (1 with fix_scale)
  double translation_m = 0.0;         ///< how far the keyframe moved (loop correction and pose graph)
  double rotation_deg = 0.0;          ///< how much it turned
  int keyframes = 0;                  ///< essential-graph vertices
  int essential_edges = 0;
  double correction_ms = 0.0;  ///< detection to pose graph, with the map lock
  bool global_ba_applied = false;
  double global_ba_ms = 0.0;
  int global_ba_keyframes = 0, global_ba_points = 0;
};

struct LoopClosingStats {
  std::uint64_t keyframes = 0;              ///< keyframes examined
  std::uint64_t consistent_candidates = 0;  ///< candidates that passed the consistency test
  std::uint64_t sim3_attempts = 0;          ///< candidates with enough BoW matches for RANSAC
  std::uint64_t global_ba_runs = 0, global_ba_dropped = 0;
  std::vector<LoopClosure> loops;
};

class LoopCloser : public KeyframeConsumer {
 public:
  /// Throws std::invalid_argument when the options are invalid.
  LoopCloser(const BowVocabulary& vocabulary, const LoopClosingOptions& options);
  ~LoopCloser() override;
  LoopCloser(const LoopCloser&) = delete;
  LoopCloser& operator=(const LoopCloser&) = delete;

  /// Called by local mapping (without the map lock). All keyframes of one
  /// LoopCloser must belong to the same Map.
  void on_keyframe(const KeyFramePtr& keyframe, Map& map) override;
  /// Processes everything queued (and its global BA), then stops the worker
  /// thread. Call after LocalMapper::finish(). Idempotent.
  void finish();
  /// Drops the queue and the consistency state (after a map reset). Waits for
  /// the keyframe being processed. Call without the map lock.
  void reset();

  LoopClosingStats stats() const;
  /// Receives one line per loop closed and per global BA (from the worker
  /// thread when threaded). Set before the first keyframe.
  void set_log(std::function<void(const std::string&)> log) { log_ = std::move(log); }
  const LoopClosingOptions& options() const { return options_; }

 private:
  struct Group {
    std::set<std::uint64_t> ids;
    int consistency = 0;
  };
  struct Match;  // an accepted loop candidate with its geometry

  void run();
  void process(const KeyFramePtr& keyframe, Map& map);
  std::vector<KeyFramePtr> detect(const KeyFramePtr& keyframe, const Map& map);
  bool compute_sim3(const KeyFramePtr& keyframe, const std::vector<KeyFramePtr>& candidates, Match* match);
  LoopClosure correct(const KeyFramePtr& keyframe, const Match& match, Map& map);
  void global_bundle_adjustment(Map& map, LoopClosure& closure);
  void log(const std::string& line) const;

  const BowVocabulary& vocabulary_;
  LoopClosingOptions options_;
  std::function<void(const std::string&)> log_;

  mutable std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<std::pair<KeyFramePtr, Map*>> queue_;
  bool busy_ = false;
  bool stop_ = false;
  std::thread worker_;

  // Worker-only state (or the inline caller's).
  std::vector<Group> groups_;
  std::uint64_t last_loop_keyframe_ = 0;
  bool has_loop_ = false;

  mutable std::mutex stats_mutex_;
  LoopClosingStats stats_;
};

}  // namespace mspipe::slam
