// Global bundle adjustment of a whole map, as after a loop closure (ORB-SLAM's
// RunGlobalBundleAdjustment): every live keyframe and point, the origin
// keyframes fixed, solved without the map lock so tracking goes on; then the
// keyframes and points created meanwhile follow their spanning-tree parent /
// reference keyframe. A breathing point (MapPoint::motion) is observed where
// it was at each keyframe's time, and the adjustment moves its rest position.
#pragma once

#include <string>

#include "tracking/map.hpp"

namespace mspipe::slam {

struct GlobalBundleAdjustmentResult {
  enum class Outcome {
    kApplied,     ///< the map has the adjusted poses and points
    kTooSmall,    ///< fewer than two keyframes: nothing to adjust
    kFailed,      ///< the solver gave no usable solution (`message` says why)
    kMapChanged,  ///< the map changed frame (loop, scale) while it ran: dropped
  };
  Outcome outcome = Outcome::kTooSmall;
  std::string message;
  int keyframes = 0, points = 0;  ///< adjusted
  double ms = 0.0;                ///< wall time, collection to application
  bool applied() const { return outcome == Outcome::kApplied; }
};

/// Adjusts `map` (takes Map::mutex() itself, twice: to collect and to apply).
/// `max_iterations` >= 1 (std::invalid_argument otherwise).
GlobalBundleAdjustmentResult global_bundle_adjustment(Map& map, int max_iterations);

}  // namespace mspipe::slam
