#include "place_recognition/keyframe_database.hpp"

#include <algorithm>

namespace mspipe::slam {

void KeyframeDatabase::add(std::uint64_t keyframe_id, const BowVector& bow) {
  if (vectors_.count(keyframe_id) != 0) erase(keyframe_id);  // re-adding replaces
  for (const auto& entry : bow) inverted_[entry.first].push_back(keyframe_id);
  vectors_.emplace(keyframe_id, bow);
}

void KeyframeDatabase::erase(std::uint64_t keyframe_id) {
  const auto it = vectors_.find(keyframe_id);
  if (it == vectors_.end()) return;
  for (const auto& entry : it->second) {
    const auto list = inverted_.find(entry.first);
    if (list == inverted_.end()) continue;
    auto& ids = list->second;
    ids.erase(std::remove(ids.begin(), ids.end(), keyframe_id), ids.end());
    if (ids.empty()) inverted_.erase(list);
  }
  vectors_.erase(it);
}

void KeyframeDatabase::clear() {
  inverted_.clear();
  vectors_.clear();
}

std::vector<PlaceCandidate> KeyframeDatabase::query(const BowVector& query, std::size_t max_results, double min_score,
                                                    const std::set<std::uint64_t>& exclude) const {
  // Only keyframes sharing a word can score above 0: the inverted index finds
  // them without touching the others.
  std::unordered_map<std::uint64_t, int> shared;
  for (const auto& entry : query) {
    const auto list = inverted_.find(entry.first);
    if (list == inverted_.end()) continue;
    for (const std::uint64_t id : list->second)
      if (exclude.count(id) == 0) ++shared[id];
  }
  std::vector<PlaceCandidate> candidates;
  candidates.reserve(shared.size());
  for (const auto& [id, words] : shared) {
    const double s = BowVocabulary::score(query, vectors_.at(id));
    if (s >= min_score) candidates.push_back({id, s, words});
  }
  // Best score first; equal scores by id, so the order never depends on hashing.
  auto better = [](const PlaceCandidate& a, const PlaceCandidate& b) {
    return a.score > b.score || (a.score == b.score && a.keyframe_id < b.keyframe_id);
  };
  if (candidates.size() > max_results) {
    std::partial_sort(candidates.begin(), candidates.begin() + static_cast<std::ptrdiff_t>(max_results),
                      candidates.end(), better);
    candidates.resize(max_results);
  } else {
    std::sort(candidates.begin(), candidates.end(), better);
  }
  return candidates;
}

}  // namespace mspipe::slam
