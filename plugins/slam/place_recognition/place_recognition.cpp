#include "place_recognition/place_recognition.hpp"

#include <algorithm>
#include <map>
#include <sstream>

namespace mspipe::slam {

std::string PlaceQueryOptions::validate() const {
  std::ostringstream why;
  if (!(min_common_words_ratio > 0 && min_common_words_ratio <= 1))
    why << "min_common_words_ratio = " << min_common_words_ratio << " must be in (0, 1]";
  else if (!(min_group_score_ratio > 0 && min_group_score_ratio <= 1))
    why << "min_group_score_ratio = " << min_group_score_ratio << " must be in (0, 1]";
  return why.str();
}

std::vector<PlaceCandidateGroup> place_candidates(const BowVector& query, const Map& map, double min_score,
                                                  const std::set<std::uint64_t>& exclude,
                                                  const PlaceQueryOptions& options) {
  const KeyframeDatabase& db = map.database();
  const std::vector<PlaceCandidate> hits = db.query(query, db.size(), 0.0, exclude);
  if (hits.empty()) return {};
  int max_common = 0;
  for (const PlaceCandidate& h : hits) max_common = std::max(max_common, h.shared_words);
  const double min_common = options.min_common_words_ratio * max_common;

  // Step 2: the keyframes that share enough words, with their scores.
  std::map<std::uint64_t, double> kept;
  for (const PlaceCandidate& h : hits)
    if (h.shared_words >= min_common) kept.emplace(h.keyframe_id, h.score);

  // Step 3: groups seeded by the kept keyframes that score high enough.
  std::vector<PlaceCandidateGroup> groups;
  double best_group = 0.0;
  for (const PlaceCandidate& h : hits) {
    if (h.shared_words < min_common || h.score < min_score) continue;
    const KeyFramePtr kf = map.keyframe(h.keyframe_id);
    if (!kf || kf->bad()) continue;
    PlaceCandidateGroup g{kf, h.score, h.score};
    for (const KeyFramePtr& n : kf->best_covisibles(options.covisibles_per_group)) {
      const auto it = kept.find(n->id);
      if (it == kept.end() || n->bad()) continue;
      g.group_score += it->second;
      if (it->second > g.score) {
        g.score = it->second;
        g.keyframe = n;
      }
    }
    best_group = std::max(best_group, g.group_score);
    groups.push_back(std::move(g));
  }

  // Step 4: the best groups, each representative once, best group first.
  std::stable_sort(groups.begin(), groups.end(), [](const PlaceCandidateGroup& a, const PlaceCandidateGroup& b) {
    return a.group_score > b.group_score;
  });
  std::vector<PlaceCandidateGroup> out;
  std::set<std::uint64_t> seen;
  const double min_group = options.min_group_score_ratio * best_group;
  for (PlaceCandidateGroup& g : groups) {
    if (g.group_score <= min_group && g.group_score < best_group) continue;
    if (!seen.insert(g.keyframe->id).second) continue;
    out.push_back(std::move(g));
  }
  return out;
}

std::vector<KeyFramePtr> relocalization_candidates(const BowVector& query, const Map& map,
                                                   const PlaceQueryOptions& options) {
  std::vector<KeyFramePtr> out;
  for (PlaceCandidateGroup& g : place_candidates(query, map, 0.0, {}, options)) out.push_back(std::move(g.keyframe));
  return out;
}

std::vector<KeyFramePtr> loop_candidates(const KeyFrame& keyframe, double min_score, const Map& map,
                                         const PlaceQueryOptions& options) {
  std::set<std::uint64_t> exclude{keyframe.id};
  for (const auto& [id, entry] : keyframe.connections()) exclude.insert(id);
  std::vector<KeyFramePtr> out;
  for (PlaceCandidateGroup& g : place_candidates(keyframe.features.bow, map, min_score, exclude, options))
    if (exclude.count(g.keyframe->id) == 0) out.push_back(std::move(g.keyframe));
  return out;
}

double lowest_covisible_score(const KeyFrame& keyframe) {
  double lowest = 1.0;
  for (const KeyFramePtr& n : keyframe.covisibles()) {
    if (n->bad() || !n->features.has_bow) continue;
    lowest = std::min(lowest, BowVocabulary::score(keyframe.features.bow, n->features.bow));
  }
  return lowest;
}

}  // namespace mspipe::slam
