// An inverted index from vocabulary words to the keyframes that contain them,
// for place recognition (loop candidates and relocalisation candidates).
#pragma once

#include <cstdint>
#include <set>
#include <unordered_map>
#include <vector>

#include "features/bow_vocabulary.hpp"

namespace mspipe::slam {

struct PlaceCandidate {
  std::uint64_t keyframe_id = 0;
  double score = 0.0;  ///< BowVocabulary::score against the query
  int shared_words = 0;
};

class KeyframeDatabase {
 public:
  void add(std::uint64_t keyframe_id, const BowVector& bow);
  void erase(std::uint64_t keyframe_id);
  void clear();
  /// Keyframes sharing words with `query`, best score first, at most
  /// `max_results`, excluding `exclude`, only those with a score >= `min_score`.
  std::vector<PlaceCandidate> query(const BowVector& query, std::size_t max_results, double min_score = 0.0,
                                    const std::set<std::uint64_t>& exclude = {}) const;
  std::size_t size() const { return vectors_.size(); }

 private:
  std::unordered_map<std::uint32_t, std::vector<std::uint64_t>> inverted_;
  std::unordered_map<std::uint64_t, BowVector> vectors_;
};

}  // namespace mspipe::slam
