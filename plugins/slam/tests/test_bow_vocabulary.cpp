#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "features/bow_vocabulary.hpp"
#include "features/orb_extractor.hpp"
#include "scratch_dir.hpp"
#include "synthetic_endoscope.hpp"

namespace mspipe::slam {
namespace {

namespace fs = std::filesystem;

const std::string kCommitted = std::string(MSPIPE_SOURCE_DIR) + "/plugins/slam/vocabulary/orb_k10_l4.msvoc";

fs::path temp_file(const std::string& name) {
  static const fs::path dir = mspipe::testing::scratch_dir("bow");  // one folder for every file of the process
  return dir / name;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << s;
}

// ORB descriptors of a few synthetic frames (two seeds).
const std::vector<cv::Mat>& synthetic_descriptors() {
  static const std::vector<cv::Mat> all = [] {
    std::vector<cv::Mat> out;
    const OrbExtractor extractor{OrbExtractorOptions{}};
    for (std::uint64_t seed : {1u, 2u}) {
      synthetic::SyntheticEndoscopeOptions o = synthetic::SyntheticEndoscopeOptions::ideal();
      o.seed = seed;
      o.tof = false;
      const synthetic::SyntheticEndoscope scene(o);
      for (std::uint64_t k : {0u, 30u, 60u}) {
        const synthetic::SyntheticSample s = scene.render(k);
        cv::Mat grey;
        cv::cvtColor(s.frame.image, grey, cv::COLOR_BGR2GRAY);
        out.push_back(extractor.extract(grey, s.frame.mask).descriptors);
      }
    }
    return out;
  }();
  return all;
}

VocabularyTrainingOptions small_options() {
  VocabularyTrainingOptions o;
  o.branching = 6;
  o.depth = 3;
  o.seed = 5;
  return o;
}

double l1(const BowVector& v) {
  double s = 0;
  for (const auto& e : v) s += e.second;
  return s;
}

cv::Mat flip_bits(const cv::Mat& d, int bits, std::mt19937& rng) {
  cv::Mat out = d.clone();
  std::uniform_int_distribution<int> pick(0, 255);
  for (int i = 0; i < bits; ++i) {
    const int b = pick(rng);
    out.at<std::uint8_t>(0, b / 8) ^= static_cast<std::uint8_t>(1u << (b % 8));
  }
  return out;
}

TEST(BowVocabulary, OptionsValidateNamesFieldValueAndBound) {
  VocabularyTrainingOptions o;
  EXPECT_EQ(o.validate(), "");
  o.branching = 1;
  EXPECT_EQ(o.validate(), "branching = 1: must be in [2, 1000]");
  o = {};
  o.depth = 0;
  EXPECT_EQ(o.validate(), "depth = 0: must be in [1, 16]");
  o = {};
  o.kmeans_iterations = 0;
  EXPECT_EQ(o.validate(), "kmeans_iterations = 0: must be >= 1");
  EXPECT_THROW(BowVocabulary::train(synthetic_descriptors(), o), std::invalid_argument);
}

TEST(BowVocabulary, TrainRejectsBadDescriptors) {
  EXPECT_THROW(BowVocabulary::train({}, {}), std::invalid_argument);
  EXPECT_THROW(BowVocabulary::train({cv::Mat(10, 16, CV_8U, cv::Scalar(0))}, {}), std::invalid_argument);
  EXPECT_THROW(BowVocabulary::train({cv::Mat(10, 32, CV_32F, cv::Scalar(0))}, {}), std::invalid_argument);
  EXPECT_THROW(BowVocabulary::train({cv::Mat(10, 32, CV_8U, cv::Scalar(3))}, {}), std::invalid_argument);
  EXPECT_THROW(BowVocabulary().transform(cv::Mat(1, 32, CV_8U), nullptr), std::logic_error);
}

// Known clusters: 10 random centres with 40 noisy copies each (12 of 256
// bits flipped). One level of 10 branches must recover them: every copy of a
// centre falls in that centre's word, and no two centres share a word.
TEST(BowVocabulary, KMediansRecoversKnownClusters) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<cv::Mat> centres, images(4);
  for (int c = 0; c < 10; ++c) {
    cv::Mat d(1, 32, CV_8U);
    for (int b = 0; b < 32; ++b) d.at<std::uint8_t>(0, b) = static_cast<std::uint8_t>(byte(rng));
    centres.push_back(d);
    for (int i = 0; i < 40; ++i) images[i % 4].push_back(flip_bits(d, 12, rng));
  }
  VocabularyTrainingOptions o;
  o.branching = 10;
  o.depth = 1;
  o.seed = 3;
  const BowVocabulary v = BowVocabulary::train(images, o);
  ASSERT_EQ(v.size(), 10u);
  std::set<std::uint32_t> words;
  for (int c = 0; c < 10; ++c) {
    BowVector bow;
    v.transform(centres[c], &bow);
    ASSERT_EQ(bow.size(), 0u) << "every word is in every image: its IDF is 0";
    FeatureVector fv;
    cv::Mat copies;
    for (int i = 0; i < 20; ++i) copies.push_back(flip_bits(centres[c], 12, rng));
    v.transform(copies, &bow, &fv, 0);
    ASSERT_EQ(fv.size(), 1u) << "the copies of centre " << c << " fall into " << fv.size() << " words";
    words.insert(fv.begin()->first);
  }
  EXPECT_EQ(words.size(), 10u);
}

TEST(BowVocabulary, TransformGivesNormalisedVectorsAndFeatureVectors) {
  const BowVocabulary v = BowVocabulary::train(synthetic_descriptors(), small_options());
  EXPECT_EQ(v.branching(), 6);
  EXPECT_EQ(v.depth(), 3);
  EXPECT_GT(v.size(), 150u);
  EXPECT_LE(v.size(), 216u);
  EXPECT_EQ(v.training_images(), 6u);
  const cv::Mat& d = synthetic_descriptors()[1];
  BowVector bow;
  FeatureVector fv;
  v.transform(d, &bow, &fv, 1);
  EXPECT_NEAR(l1(bow), 1.0, 1e-12);
  EXPECT_NEAR(BowVocabulary::score(bow, bow), 1.0, 1e-12);
  std::vector<int> seen(static_cast<std::size_t>(d.rows), 0);
  for (const auto& [node, indexes] : fv) {
    EXPECT_LT(node, v.num_nodes());
    EXPECT_TRUE(std::is_sorted(indexes.begin(), indexes.end()));
    for (int i : indexes) ++seen[i];
  }
  for (int s : seen) ASSERT_EQ(s, 1) << "each feature is under exactly one node";
  EXPECT_GT(fv.size(), 5u);
  EXPECT_LE(fv.size(), 36u) << "at one level above the leaves of a 6^3 tree";
  // Levels up beyond the depth: everything under the root.
  v.transform(d, nullptr, &fv, 5);
  ASSERT_EQ(fv.size(), 1u);
  EXPECT_EQ(fv.begin()->first, 0u);
  EXPECT_EQ(fv.begin()->second.size(), static_cast<std::size_t>(d.rows));
  EXPECT_THROW(v.transform(d, &bow, &fv, -1), std::invalid_argument);
}

TEST(BowVocabulary, ScoreIsTheL1Score) {
  const BowVector a = {{1, 0.5}, {2, 0.25}, {7, 0.25}};
  const BowVector b = {{2, 0.5}, {7, 0.125}, {9, 0.375}};
  const BowVector c = {{3, 1.0}};
  // 1 - |a - b|_1 / 2 = 1 - (0.5 + 0.25 + 0.125 + 0.375) / 2
  EXPECT_NEAR(BowVocabulary::score(a, b), 0.375, 1e-12);
  EXPECT_NEAR(BowVocabulary::score(b, a), 0.375, 1e-12);
  EXPECT_NEAR(BowVocabulary::score(a, a), 1.0, 1e-12);
  EXPECT_EQ(BowVocabulary::score(a, c), 0.0);
  EXPECT_EQ(BowVocabulary::score(a, {}), 0.0);
}

TEST(BowVocabulary, TrainingIsDeterministicForASeed) {
  const BowVocabulary a = BowVocabulary::train(synthetic_descriptors(), small_options());
  const BowVocabulary b = BowVocabulary::train(synthetic_descriptors(), small_options());
  const fs::path pa = temp_file("a.msvoc"), pb = temp_file("b.msvoc");
  a.save(pa.string());
  b.save(pb.string());
  EXPECT_EQ(read_bytes(pa), read_bytes(pb));
  VocabularyTrainingOptions other = small_options();
  other.seed = 6;
  BowVocabulary::train(synthetic_descriptors(), other).save(pb.string());
  EXPECT_NE(read_bytes(pa), read_bytes(pb));
}

TEST(BowVocabulary, SaveLoadRoundTripGivesIdenticalTransforms) {
  const BowVocabulary v = BowVocabulary::train(synthetic_descriptors(), small_options());
  const fs::path p = temp_file("round_trip.msvoc");
  v.save(p.string());
  // Atomic write: nothing but the file itself is left in the folder.
  for (const auto& e : fs::directory_iterator(p.parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
  const BowVocabulary w = BowVocabulary::load(p.string());
  EXPECT_EQ(w.size(), v.size());
  EXPECT_EQ(w.num_nodes(), v.num_nodes());
  EXPECT_EQ(w.branching(), v.branching());
  EXPECT_EQ(w.depth(), v.depth());
  EXPECT_EQ(w.training_images(), v.training_images());
  EXPECT_EQ(w.training_descriptors(), v.training_descriptors());
  for (std::uint32_t i = 0; i < v.size(); ++i) ASSERT_EQ(w.idf(i), v.idf(i));
  for (const cv::Mat& d : synthetic_descriptors()) {
    BowVector b1, b2;
    FeatureVector f1, f2;
    v.transform(d, &b1, &f1, 2);
    w.transform(d, &b2, &f2, 2);
    EXPECT_EQ(b1, b2);
    EXPECT_EQ(f1, f2);
  }
  // Saving the loaded vocabulary reproduces the file byte for byte.
  const fs::path q = temp_file("round_trip_2.msvoc");
  w.save(q.string());
  EXPECT_EQ(read_bytes(p), read_bytes(q));
}

TEST(BowVocabulary, BadFilesGiveErrorsNamingTheFile) {
  const BowVocabulary v = BowVocabulary::train(synthetic_descriptors(), small_options());
  const fs::path good = temp_file("good.msvoc");
  v.save(good.string());
  const std::string bytes = read_bytes(good);

  auto expect_error = [](const fs::path& p, const std::string& what) {
    try {
      BowVocabulary::load(p.string());
      ADD_FAILURE() << "no error for " << p;
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
    }
  };
  expect_error(temp_file("missing.msvoc"), "cannot open");

  const fs::path truncated = temp_file("truncated.msvoc");
  write_bytes(truncated, bytes.substr(0, bytes.size() / 2));
  expect_error(truncated, "truncated");
  write_bytes(truncated, bytes.substr(0, 20));
  expect_error(truncated, "truncated");

  const fs::path foreign = temp_file("foreign.msvoc");
  write_bytes(foreign, "# ORB-SLAM2 text vocabulary\n10 6 0 0\n0 0 252 188 ...\n");
  expect_error(foreign, "not an mspipe vocabulary");

  const fs::path corrupt = temp_file("corrupt.msvoc");
  std::string flipped = bytes;
  flipped[bytes.size() / 2] = static_cast<char>(flipped[bytes.size() / 2] ^ 0x20);
  write_bytes(corrupt, flipped);
  expect_error(corrupt, "checksum");

  std::string newer = bytes;
  newer[8] = 2;  // version field
  write_bytes(corrupt, newer);
  expect_error(corrupt, "version 2");

  write_bytes(corrupt, bytes + "extra");
  expect_error(corrupt, "trailing");
}

TEST(BowVocabulary, CommittedVocabularyLoads) {
  ASSERT_TRUE(fs::exists(kCommitted)) << kCommitted;
  const BowVocabulary v = BowVocabulary::load(kCommitted);
  EXPECT_EQ(v.branching(), 10);
  EXPECT_EQ(v.depth(), 4);
  EXPECT_GT(v.size(), 8000u);
  EXPECT_LE(v.size(), 10000u);
  EXPECT_LT(fs::file_size(kCommitted), 1u << 20);
}

// slambook's loop_10frames: a desk seen from ten viewpoints; the camera goes
// round the desk and frame 10 returns to frame 1's viewpoint (the monitor,
// keyboard and phone head-on). With the committed vocabulary (which never saw
// these images) each of the two is the other's best match. (Frames next to
// each other in the loop also overlap, e.g. 7-8 and 8-9 share the floor:
// they score a little below the revisit; see docs/slam-vocabulary.md.)
TEST(BowVocabulary, CommittedVocabularyFindsTheRevisitInLoop10Frames) {
  const std::string folder = std::string(MSPIPE_SHARED_DATA) + "/slambook/loop_10frames";
  if (!fs::exists(folder + "/1.png")) GTEST_SKIP() << "missing " << folder;
  ASSERT_TRUE(fs::exists(kCommitted)) << kCommitted;
  const BowVocabulary v = BowVocabulary::load(kCommitted);
  const OrbExtractor extractor{OrbExtractorOptions{}};
  std::vector<BowVector> bows(10);
  for (int i = 0; i < 10; ++i) {
    const std::string file = folder + "/" + std::to_string(i + 1) + ".png";
    const cv::Mat grey = cv::imread(file, cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(grey.empty()) << file;
    v.transform(extractor.extract(grey).descriptors, &bows[i]);
  }
  // Best and second-best match of a query among the other frames.
  auto ranking = [&](int query) {
    std::vector<std::pair<double, int>> scores;
    for (int j = 0; j < 10; ++j)
      if (j != query) scores.emplace_back(BowVocabulary::score(bows[query], bows[j]), j);
    std::sort(scores.rbegin(), scores.rend());
    return scores;
  };
  for (const auto& [query, revisit] : {std::pair{9, 0}, std::pair{0, 9}}) {
    const auto r = ranking(query);
    EXPECT_EQ(r[0].second, revisit) << "frame " << query + 1 << "'s best match is frame " << r[0].second + 1;
    // Clearly ahead of the runner-up, not by a rounding error.
    EXPECT_GT(r[0].first, 1.05 * r[1].first)
        << "frame " << query + 1 << ": " << r[0].first << " vs frame " << r[1].second + 1 << " " << r[1].first;
  }
}

}  // namespace
}  // namespace mspipe::slam
