#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <vector>

#include "place_recognition/keyframe_database.hpp"

namespace mspipe::slam {
namespace {

BowVector normalised(std::vector<std::pair<std::uint32_t, double>> entries) {
  double sum = 0;
  for (const auto& e : entries) sum += e.second;
  BowVector v;
  for (const auto& e : entries) v[e.first] += e.second / sum;
  return v;
}

TEST(KeyframeDatabase, QueryRanksByScoreAndCountsSharedWords) {
  KeyframeDatabase db;
  const BowVector query = normalised({{1, 1}, {2, 1}, {3, 1}, {4, 1}});
  db.add(10, normalised({{1, 1}, {2, 1}, {3, 1}, {4, 1}}));  // identical: score 1
  db.add(11, normalised({{1, 1}, {2, 1}, {9, 2}}));          // 0.25 + 0.25
  db.add(12, normalised({{4, 1}, {8, 3}}));                  // 0.25
  db.add(13, normalised({{7, 1}, {8, 1}}));                  // nothing shared
  EXPECT_EQ(db.size(), 4u);
  const auto r = db.query(query, 10);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].keyframe_id, 10u);
  EXPECT_NEAR(r[0].score, 1.0, 1e-12);
  EXPECT_EQ(r[0].shared_words, 4);
  EXPECT_EQ(r[1].keyframe_id, 11u);
  EXPECT_NEAR(r[1].score, 0.5, 1e-12);
  EXPECT_EQ(r[1].shared_words, 2);
  EXPECT_EQ(r[2].keyframe_id, 12u);
  EXPECT_NEAR(r[2].score, 0.25, 1e-12);
  EXPECT_EQ(r[2].shared_words, 1);

  const auto top = db.query(query, 2);
  ASSERT_EQ(top.size(), 2u);
  EXPECT_EQ(top[1].keyframe_id, 11u);
  const auto good = db.query(query, 10, 0.4);
  ASSERT_EQ(good.size(), 2u);
  const auto others = db.query(query, 10, 0.0, {10, 12});
  ASSERT_EQ(others.size(), 1u);
  EXPECT_EQ(others[0].keyframe_id, 11u);
  EXPECT_TRUE(db.query(BowVector{}, 10).empty());
}

TEST(KeyframeDatabase, EraseReaddAndClear) {
  KeyframeDatabase db;
  const BowVector a = normalised({{1, 1}, {2, 1}});
  db.add(1, a);
  db.add(2, a);
  db.erase(1);
  db.erase(99);  // unknown: nothing happens
  auto r = db.query(a, 10);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].keyframe_id, 2u);
  // Adding an id again replaces its vector (no stale postings).
  db.add(2, normalised({{5, 1}}));
  EXPECT_TRUE(db.query(a, 10).empty());
  EXPECT_EQ(db.size(), 1u);
  db.clear();
  EXPECT_EQ(db.size(), 0u);
  EXPECT_TRUE(db.query(normalised({{5, 1}}), 10).empty());
}

// Against brute force over random sparse vectors: the same candidates, the
// same scores, best first, ties by id.
TEST(KeyframeDatabase, QueryAgreesWithBruteForce) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<std::uint32_t> word(0, 400);
  std::uniform_real_distribution<double> weight(0.1, 1.0);
  auto random_vector = [&] {
    std::vector<std::pair<std::uint32_t, double>> e;
    for (int i = 0; i < 30; ++i) e.emplace_back(word(rng), weight(rng));
    return normalised(e);
  };
  KeyframeDatabase db;
  std::vector<BowVector> vectors;
  for (std::uint64_t id = 0; id < 200; ++id) {
    vectors.push_back(random_vector());
    db.add(id, vectors.back());
  }
  for (int q = 0; q < 10; ++q) {
    const BowVector query = random_vector();
    std::vector<PlaceCandidate> expected;
    for (std::uint64_t id = 0; id < vectors.size(); ++id) {
      int shared = 0;
      for (const auto& e : query) shared += vectors[id].count(e.first) ? 1 : 0;
      if (shared > 0) expected.push_back({id, BowVocabulary::score(query, vectors[id]), shared});
    }
    std::sort(expected.begin(), expected.end(), [](const PlaceCandidate& a, const PlaceCandidate& b) {
      return a.score > b.score || (a.score == b.score && a.keyframe_id < b.keyframe_id);
    });
    expected.resize(std::min<std::size_t>(expected.size(), 15));
    const auto got = db.query(query, 15);
    ASSERT_EQ(got.size(), expected.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].keyframe_id, expected[i].keyframe_id);
      EXPECT_DOUBLE_EQ(got[i].score, expected[i].score);
      EXPECT_EQ(got[i].shared_words, expected[i].shared_words);
    }
  }
}

}  // namespace
}  // namespace mspipe::slam
