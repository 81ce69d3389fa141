// Relocalisation (ORB-SLAM's Tracking::Relocalization) as the tracker's
// Relocalizer hook: when tracking is lost, or on the first frame in a loaded
// map, find where the frame is from the map alone.
//
// For each place candidate of the frame's BoW vector (place_recognition.hpp):
// BoW-guided matches to the keyframe's points (ratio 0.75, orientation
// check), at least min_bow_matches; EPnP RANSAC (pnp_solver.hpp); pose
// optimisation on the inliers; when fewer than min_inliers remain, a search by
// projection of the keyframe's other points (radius 10 px, then 3 px) and a
// new optimisation. The first candidate with min_inliers inliers wins.
//
//   BowRelocalizer relocalizer(vocabulary);
//   tracker.set_relocalizer(&relocalizer);
#pragma once

#include <cstdint>
#include <mutex>
#include <string>

#include "features/bow_vocabulary.hpp"
#include "geometry/pnp_solver.hpp"
#include "place_recognition/place_recognition.hpp"
#include "tracking/frame_pose.hpp"
#include "tracking/map.hpp"
#include "tracking/slam_frame.hpp"
#include "tracking/slam_hooks.hpp"

namespace mspipe::slam {

struct RelocalizationOptions {
  int min_bow_matches = 15;    ///< matches to a candidate needed to try PnP, >= 4
  int min_inliers = 50;        ///< inliers after pose optimisation to accept, >= min_pnp_inliers
  int min_pnp_inliers = 10;    ///< inliers of PnP RANSAC and of the first optimisation, >= 4
  double bow_nn_ratio = 0.75;  ///< best / second-best descriptor distance, in (0, 1]
  int pnp_iterations = 300;    ///< RANSAC iterations per candidate, >= 1
  double pnp_chi2 = 5.991;     ///< inlier bound on the squared reprojection error / sigma^2, > 0
  PlaceQueryOptions place;
  std::uint64_t seed = 0;  ///< PnP RANSAC seed (combined with the frame id)
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

struct RelocalizationStats {
  std::uint64_t attempts = 0;  ///< frames relocalize() was called for
  std::uint64_t successes = 0;
  std::uint64_t candidates_tried = 0;   ///< candidates with enough BoW matches for PnP
  int last_inliers = 0;                 ///< of the last success
  std::uint64_t last_keyframe = kNoId;  ///< keyframe of the last success
};

/// Also usable on its own (no tracker): relocalize() leaves `frame` with its
/// pose, reference keyframe and inlier map points.
class BowRelocalizer : public Relocalizer {
 public:
  /// Throws std::invalid_argument when the options are invalid.
  explicit BowRelocalizer(const BowVocabulary& vocabulary, const RelocalizationOptions& options = {});

  /// Map::mutex() must be held (the tracker does). On failure `frame` keeps
  /// no matches and its previous pose.
  bool relocalize(SlamFrame& frame, Map& map) override;

  RelocalizationStats stats() const;
  const RelocalizationOptions& options() const { return options_; }

 private:
  bool try_candidate(SlamFrame& frame, const KeyFramePtr& keyframe);

  const BowVocabulary& vocabulary_;
  RelocalizationOptions options_;
  mutable std::mutex stats_mutex_;
  RelocalizationStats stats_;
};

}  // namespace mspipe::slam
