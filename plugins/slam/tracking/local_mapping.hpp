// Local mapping (ORB-SLAM's LocalMapping): for each new keyframe, attach its
// matched points, cull recently created points that are rarely found,
// triangulate new points with its covisible keyframes (epipolar search,
// parallax, depth, reprojection and scale checks), fuse duplicates with the
// neighbours, run a local bundle adjustment (the keyframe, its covisibles,
// their points; the other observers fixed) and cull keyframes whose points
// are 90 % seen by three others at the same or finer scale.
//
// Threaded: a worker thread takes keyframes from a queue (parallel pipeline
// runs); the Ceres solve of the local BA runs on a copy without the map lock.
// Inline: insert_keyframe() processes the keyframe before returning, so a
// sequential run is deterministic.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <list>
#include <mutex>
#include <string>
#include <thread>

#include "features/bow_vocabulary.hpp"
#include "tracking/map.hpp"
#include "tracking/slam_hooks.hpp"

namespace mspipe::slam {

struct LocalMappingOptions {
  bool monocular = true;
  bool threaded = false;
  int ba_iterations = 10;            ///< per local-BA pass (Ceres iterations), >= 1
  double keyframe_redundancy = 0.9;  ///< cull a keyframe when this fraction of its points is seen by 3 others, (0, 1]
  int triangulation_neighbours = 0;  ///< covisibles to triangulate with; 0: 20 monocular, 10 stereo/RGB-D
  std::string validate() const;
};

struct LocalMappingStats {
  std::uint64_t keyframes = 0;
  std::uint64_t points_created = 0;
  std::uint64_t points_culled = 0;
  std::uint64_t keyframes_culled = 0;
  std::uint64_t local_ba_runs = 0;
  double local_ba_ms_total = 0.0;
};

class LocalMapper {
 public:
  LocalMapper(Map& map, const BowVocabulary& vocabulary, const LocalMappingOptions& options);
  ~LocalMapper();
  LocalMapper(const LocalMapper&) = delete;
  LocalMapper& operator=(const LocalMapper&) = delete;

  /// Hands over a keyframe created by tracking. Call without the map lock.
  void insert_keyframe(const KeyFramePtr& keyframe);
  /// Whether it is idle (tracking's keyframe decision uses this).
  bool accepts_keyframes() const;
  std::size_t queue_size() const;
  /// Processes everything queued, then stops the worker thread. Idempotent.
  void finish();
  /// Drops the queue and the recent-point list (map reset). Call without the map lock.
  void reset();

  void set_keyframe_consumer(KeyframeConsumer* consumer) { consumer_ = consumer; }
  LocalMappingStats stats() const;

 private:
  void run();
  void process(const KeyFramePtr& keyframe);
  void process_new_keyframe(const KeyFramePtr& keyframe);
  void cull_recent_points(const KeyFrame& keyframe);
  void create_new_points(const KeyFramePtr& keyframe);
  void search_in_neighbours(const KeyFramePtr& keyframe);
  void local_bundle_adjustment(const KeyFramePtr& keyframe);
  void cull_keyframes(const KeyFramePtr& keyframe);
  bool has_queued() const;

  Map& map_;
  const BowVocabulary& vocabulary_;
  LocalMappingOptions options_;
  KeyframeConsumer* consumer_ = nullptr;

  mutable std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<KeyFramePtr> queue_;
  bool busy_ = false;
  bool stop_ = false;
  std::thread worker_;

  std::list<MapPointPtr> recent_points_;  // worker-only (or inline caller)
  mutable std::mutex stats_mutex_;
  LocalMappingStats stats_;
};

}  // namespace mspipe::slam
