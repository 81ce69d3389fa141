// Candidate keyframes for a place (ORB-SLAM's DetectRelocalizationCandidates
// and DetectLoopCandidates) from the map's KeyframeDatabase: keyframes that
// share many words with the query, grouped with their best covisibles so that
// a place seen by several keyframes outranks a single lucky hit.
//
//   1. every keyframe sharing a word with the query (minus `exclude`);
//   2. keep those sharing more than min_common_words_ratio x the best count;
//   3. each kept keyframe with a score >= min_score seeds a group: itself and
//      its covisibles_per_group best covisibles that were kept in step 2; the
//      group's score is the sum of their scores, its representative the best;
//   4. keep the representatives of groups scoring above
//      min_group_score_ratio x the best group score, best group first.
//
// Call with Map::mutex() held.
#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "features/bow_vocabulary.hpp"
#include "tracking/map.hpp"

namespace mspipe::slam {

struct PlaceQueryOptions {
  double min_common_words_ratio = 0.8;    ///< step 2, in (0, 1]
  std::size_t covisibles_per_group = 10;  ///< step 3
  double min_group_score_ratio = 0.75;    ///< step 4, in (0, 1]
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

struct PlaceCandidateGroup {
  KeyFramePtr keyframe;      ///< the group's best-scoring keyframe
  double group_score = 0.0;  ///< sum of the group's scores
  double score = 0.0;        ///< the representative's own score
};

/// Steps 1-4 for a query vector. Keyframes no longer in the map are skipped.
std::vector<PlaceCandidateGroup> place_candidates(const BowVector& query, const Map& map, double min_score,
                                                  const std::set<std::uint64_t>& exclude,
                                                  const PlaceQueryOptions& options = {});

/// Relocalisation: any keyframe of the map may match (min_score 0).
std::vector<KeyFramePtr> relocalization_candidates(const BowVector& query, const Map& map,
                                                   const PlaceQueryOptions& options = {});

/// Loop detection for `keyframe` (its BoW computed): the keyframe and its
/// covisibles are excluded, and a candidate must score at least `min_score`
/// (the lowest score between the keyframe and its covisibles).
std::vector<KeyFramePtr> loop_candidates(const KeyFrame& keyframe, double min_score, const Map& map,
                                         const PlaceQueryOptions& options = {});

/// The lowest BoW score between `keyframe` and its live covisibles; 1 when it
/// has none (then nothing can be a loop candidate).
double lowest_covisible_score(const KeyFrame& keyframe);

}  // namespace mspipe::slam
