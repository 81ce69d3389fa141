// Extension points of the SLAM for the parts built on top of tracking and
// local mapping: relocalisation (called by tracking when it is lost) and
// consumers of new keyframes (loop closing, map saving), called by local
// mapping after each keyframe is fully processed.
#pragma once

#include "tracking/map.hpp"
#include "tracking/slam_frame.hpp"

namespace mspipe::slam {

class Relocalizer {
 public:
  virtual ~Relocalizer() = default;
  /// Called by tracking, with Map::mutex() held, for a frame while tracking is
  /// lost. On success: give `frame` a pose and its matched points (inliers
  /// only) and return true; tracking then continues with the local map.
  virtual bool relocalize(SlamFrame& frame, Map& map) = 0;
};

class KeyframeConsumer {
 public:
  virtual ~KeyframeConsumer() = default;
  /// Called by local mapping, without Map::mutex() held, once `keyframe` is in
  /// the map, its points created and fused, local BA and culling done, and it
  /// is in the map's KeyframeDatabase. `keyframe` may already be bad.
  virtual void on_keyframe(const KeyFramePtr& keyframe, Map& map) = 0;
};

}  // namespace mspipe::slam
