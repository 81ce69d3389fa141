#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "dynamic/epipolar_filter.hpp"
#include "dynamic/filter_catalog.hpp"
#include "synthetic_filter_input.hpp"
#include "two_view_fixture.hpp"

namespace mspipe::slam {
namespace {

using testing::make_two_view;
using testing::two_view_input;

// Every fifth point moved by 3 px across its true epipolar line: flagged; the
// others (0.2 px noise) pass; F agrees with the true one.
TEST(EpipolarFilter, FlagsPointsMovedAcrossTheirEpipolarLine) {
  const auto v = make_two_view(300, {0.12, 0.03, 0.05}, 4.0, 1);
  std::vector<Eigen::Vector2d> shift(v.points.size(), Eigen::Vector2d::Zero());
  for (std::size_t i = 0; i < shift.size(); i += 5) shift[i] = 3.0 * testing::epipolar_normal(v, i);
  const FeatureFilterInput in = two_view_input(v, shift, 0.2, 2);
  EpipolarOptions o;
  o.model = EpipolarOptions::Model::kAuto;
  EpipolarFilter filter(o);
  FeatureFilterVerdict verdict;
  filter.evaluate(in, verdict);
  ASSERT_TRUE(filter.last_result().estimated);
  EXPECT_FALSE(filter.last_result().homography) << "a translating camera over a deep scene is not degenerate";
  for (std::size_t i = 0; i < shift.size(); ++i) {
    EXPECT_EQ(verdict.tested[i], 1);
    EXPECT_EQ(verdict.dynamic[i], i % 5 == 0 ? 1 : 0)
        << "point " << i << " distance " << filter.last_result().distance_px[i];
  }
  // The estimate's epipolar lines match the true ones for noise-free static points.
  const Eigen::Matrix3d& F = filter.last_result().F;
  for (std::size_t i = 1; i < v.points.size(); i += 5) {
    const Eigen::Vector2d prev = in.previous_pixel[i];
    const Eigen::Vector2d cur = v.camera.project(v.T_cw_current * v.points[i]);
    const Eigen::Vector3d l = F * prev.homogeneous();
    EXPECT_LT(std::abs(cur.homogeneous().dot(l)) / std::hypot(l.x(), l.y()), 0.3);
  }
  // classify() merges into the caller's verdicts without clearing them.
  std::vector<std::uint8_t> dynamic(in.keypoints.size(), 0);
  dynamic[1] = 1;
  filter.classify(in, dynamic);
  EXPECT_EQ(dynamic[0], 1);
  EXPECT_EQ(dynamic[1], 1);
  EXPECT_EQ(dynamic[2], 0);
}

// A moving object carrying most of the matches (a large instrument close to
// the lens) has its own consistent epipolar geometry, which RANSAC prefers.
// Suspected by earlier evidence (a semantic filter), it is left out of the
// estimate: F is the static scene's, and the object's matches are still measured.
TEST(EpipolarFilter, SuspectedMatchesAreMeasuredButNotEstimatedFrom) {
  const auto scene = make_two_view(120, {0.12, 0.03, 0.05}, 4.0, 11);
  const auto object = make_two_view(240, {-0.10, 0.08, 0.0}, -3.0, 12);
  std::mt19937_64 rng(13);
  std::normal_distribution<double> noise(0.0, 0.2);
  std::vector<Eigen::Vector2d> previous, current;
  std::vector<std::uint8_t> suspected;
  for (const auto* v : {&scene, &object})
    for (const Eigen::Vector3d& X : v->points) {
      previous.push_back(v->camera.project(v->T_cw_previous * X) + Eigen::Vector2d(noise(rng), noise(rng)));
      current.push_back(v->camera.project(v->T_cw_current * X) + Eigen::Vector2d(noise(rng), noise(rng)));
      suspected.push_back(v == &object ? 1 : 0);
    }
  EpipolarOptions o;
  o.model = EpipolarOptions::Model::kFundamental;
  auto static_outliers = [&](const EpipolarResult& r) {
    int n = 0;
    for (std::size_t i = 0; i < scene.points.size(); ++i) n += r.distance_px[i] > o.threshold_px ? 1 : 0;
    return n;
  };
  const EpipolarResult blind = epipolar_distances(previous, current, o);
  ASSERT_TRUE(blind.estimated);
  EXPECT_GT(static_outliers(blind), 60) << "without the suspicion the object's geometry wins";
  const EpipolarResult informed = epipolar_distances(previous, current, o, {}, suspected);
  ASSERT_TRUE(informed.estimated);
  EXPECT_EQ(informed.estimation_matches, 120);
  ASSERT_EQ(informed.distance_px.size(), previous.size());
  EXPECT_LE(static_outliers(informed), 3);
  int object_outliers = 0;
  for (std::size_t i = scene.points.size(); i < previous.size(); ++i)
    object_outliers += informed.distance_px[i] > o.threshold_px ? 1 : 0;
  EXPECT_GT(object_outliers, 200);
  // Too little left unsuspected: every match is used, as without suspicion.
  std::vector<std::uint8_t> almost_all(previous.size(), 1);
  for (std::size_t i = 0; i < 10; ++i) almost_all[i] = 0;
  const EpipolarResult fallback = epipolar_distances(previous, current, o, {}, almost_all);
  EXPECT_EQ(fallback.estimation_matches, static_cast<int>(previous.size()));
  EXPECT_EQ(fallback.distance_px, blind.distance_px);
  EXPECT_THROW(epipolar_distances(previous, current, o, {}, std::vector<std::uint8_t>(3, 0)), std::invalid_argument);
  // Through the filter: the input's suspected_dynamic is what the estimate leaves out.
  FeatureFilterInput in;
  in.camera = scene.camera;
  for (std::size_t i = 0; i < previous.size(); ++i)
    in.keypoints.emplace_back(static_cast<float>(current[i].x()), static_cast<float>(current[i].y()), 8.f);
  in.resize_to_keypoints();
  for (std::size_t i = 0; i < previous.size(); ++i) {
    in.has_previous[i] = true;
    in.previous_pixel[i] = previous[i];
  }
  in.suspected_dynamic = suspected;
  EpipolarFilter filter(o);
  FeatureFilterVerdict verdict;
  filter.evaluate(in, verdict);
  int flagged_static = 0;
  for (std::size_t i = 0; i < scene.points.size(); ++i) flagged_static += verdict.dynamic[i];
  EXPECT_LE(flagged_static, 3);
  EXPECT_EQ(filter.last_result().estimation_matches, 120);
}

// Motion along the epipolar line is invisible to F: the documented limit.
TEST(EpipolarFilter, MotionAlongTheEpipolarLineIsNotSeenByF) {
  const auto v = make_two_view(200, {0.12, 0.03, 0.05}, 4.0, 3);
  std::vector<Eigen::Vector2d> shift(v.points.size(), Eigen::Vector2d::Zero());
  for (std::size_t i = 0; i < shift.size(); i += 10) {
    const Eigen::Vector2d n = testing::epipolar_normal(v, i);
    shift[i] = 4.0 * Eigen::Vector2d(-n.y(), n.x());
  }
  EpipolarOptions o;
  o.model = EpipolarOptions::Model::kFundamental;
  EpipolarFilter filter(o);
  FeatureFilterVerdict verdict;
  filter.evaluate(two_view_input(v, shift, 0.2, 4), verdict);
  int flagged = 0;
  for (std::uint8_t d : verdict.dynamic) flagged += d;
  EXPECT_LE(flagged, 2);
}

// A camera that only turns, every eighth point moved 4 px in a random direction.
struct RotationScene {
  testing::TwoView v;
  std::vector<Eigen::Vector2d> shift;
};
RotationScene rotation_scene_with_moved_points() {
  RotationScene r{make_two_view(300, {0.0005, 0.0, 0.0}, 3.0, 5), {}};
  r.shift.assign(r.v.points.size(), Eigen::Vector2d::Zero());
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> angle(0, 2 * M_PI);
  for (std::size_t i = 0; i < r.shift.size(); i += 8) {
    const double a = angle(rng);
    r.shift[i] = 4.0 * Eigen::Vector2d(std::cos(a), std::sin(a));
  }
  return r;
}

// A camera that only turns (as about a trocar): F is degenerate and absorbs
// moving points; GRIC picks the homography, whose 2-D test flags them.
TEST(EpipolarFilter, PureRotationUsesTheHomography) {
  const RotationScene scene = rotation_scene_with_moved_points();
  const auto& v = scene.v;
  const auto& shift = scene.shift;
  const FeatureFilterInput in = two_view_input(v, shift, 0.2, 7);
  auto recall = [&](EpipolarOptions::Model model, bool& homography) {
    EpipolarOptions o;
    o.model = model;
    EpipolarFilter filter(o);
    FeatureFilterVerdict verdict;
    filter.evaluate(in, verdict);
    homography = filter.last_result().homography;
    int hit = 0, moved = 0, false_alarms = 0;
    for (std::size_t i = 0; i < shift.size(); ++i) {
      if (i % 8 == 0) {
        ++moved;
        hit += verdict.dynamic[i];
      } else {
        false_alarms += verdict.dynamic[i];
      }
    }
    EXPECT_LE(false_alarms, 3);
    return static_cast<double>(hit) / moved;
  };
  bool homography = false;
  EXPECT_GE(recall(EpipolarOptions::Model::kAuto, homography), 0.95);
  EXPECT_TRUE(homography);
  EXPECT_LT(recall(EpipolarOptions::Model::kFundamental, homography), 0.8) << "F should be degenerate here";
  EXPECT_FALSE(homography);
}

// The same with the moved points suspected: H is estimated without them, the
// model choice still finds F degenerate, and they are measured, and flagged,
// under the transfer of that H.
TEST(EpipolarFilter, SuspectedMatchesUnderTheHomography) {
  const RotationScene scene = rotation_scene_with_moved_points();
  const auto& v = scene.v;
  const auto& shift = scene.shift;
  FeatureFilterInput in = two_view_input(v, shift, 0.2, 7);
  in.suspected_dynamic.assign(in.keypoints.size(), 0);
  int suspected = 0;
  for (std::size_t i = 0; i < shift.size(); i += 8) {
    in.suspected_dynamic[i] = 1;
    ++suspected;
  }
  EpipolarFilter filter(EpipolarOptions{});
  FeatureFilterVerdict verdict;
  filter.evaluate(in, verdict);
  const EpipolarResult& r = filter.last_result();
  ASSERT_TRUE(r.estimated);
  EXPECT_TRUE(r.homography);
  EXPECT_EQ(r.estimation_matches, 300 - suspected);
  ASSERT_EQ(r.distance_px.size(), 300u);
  int hit = 0, false_alarms = 0;
  for (std::size_t i = 0; i < shift.size(); ++i) {
    EXPECT_EQ(verdict.tested[i], 1);
    (i % 8 == 0 ? hit : false_alarms) += verdict.dynamic[i];
  }
  EXPECT_GE(hit, suspected - 1);
  EXPECT_LE(false_alarms, 3);
}

TEST(EpipolarFilter, TooFewMatchesGiveNoVerdict) {
  const auto v = make_two_view(30, {0.1, 0, 0}, 2.0, 8);
  FeatureFilterInput in = two_view_input(v, std::vector<Eigen::Vector2d>(30, Eigen::Vector2d::Zero()), 0.2, 9);
  for (std::size_t i = 10; i < 30; ++i) in.has_previous[i] = false;  // 10 matches < min_matches 15
  EpipolarFilter filter(EpipolarOptions{});
  FeatureFilterVerdict verdict;
  filter.evaluate(in, verdict);
  EXPECT_FALSE(filter.last_result().estimated);
  for (std::size_t i = 0; i < 30; ++i) {
    EXPECT_EQ(verdict.tested[i], 0);
    EXPECT_EQ(verdict.dynamic[i], 0);
  }
}

// The last pair's F is reused while it explains the next pair about as well
// (a camera moving on smoothly): the verdicts are a fresh RANSAC's. A pair of
// another motion gets a new RANSAC; full_search_every bounds the reuse.
TEST(EpipolarFilter, ReusesTheLastPairsFWhileItStillFits) {
  auto pair_input = [](const Eigen::Vector3d& t, double rotation_deg, std::uint64_t seed) {
    const auto v = make_two_view(300, t, rotation_deg, seed);
    std::vector<Eigen::Vector2d> shift(v.points.size(), Eigen::Vector2d::Zero());
    for (std::size_t i = 0; i < shift.size(); i += 5) shift[i] = 3.0 * testing::epipolar_normal(v, i);
    return two_view_input(v, shift, 0.2, seed + 1);
  };
  const FeatureFilterInput first = pair_input({0.12, 0.03, 0.05}, 4.0, 1);
  const FeatureFilterInput same_motion = pair_input({0.12, 0.03, 0.05}, 4.0, 5);
  const FeatureFilterInput other_motion = pair_input({-0.02, 0.15, 0.0}, -3.0, 9);
  EpipolarOptions o;
  o.model = EpipolarOptions::Model::kFundamental;
  EpipolarFilter filter(o);
  FeatureFilterVerdict verdict, fresh;
  filter.evaluate(first, verdict);
  ASSERT_TRUE(filter.last_result().estimated);
  EXPECT_FALSE(filter.last_result().reused_f);
  filter.evaluate(same_motion, verdict);
  EXPECT_TRUE(filter.last_result().reused_f);
  EpipolarFilter(o).evaluate(same_motion, fresh);
  EXPECT_EQ(verdict.dynamic, fresh.dynamic);
  for (std::size_t i = 0; i < verdict.dynamic.size(); ++i) EXPECT_EQ(verdict.dynamic[i], i % 5 == 0 ? 1 : 0);
  filter.evaluate(other_motion, verdict);
  EXPECT_FALSE(filter.last_result().reused_f) << "the last F does not fit another motion";
  for (std::size_t i = 0; i < verdict.dynamic.size(); ++i) EXPECT_EQ(verdict.dynamic[i], i % 5 == 0 ? 1 : 0);

  o.full_search_every = 1;
  EpipolarFilter always(o);
  always.evaluate(first, verdict);
  always.evaluate(same_motion, verdict);
  EXPECT_FALSE(always.last_result().reused_f);
  o.full_search_every = 2;
  EpipolarFilter every_other(o);
  std::vector<bool> reused;
  for (int k = 0; k < 5; ++k) {
    every_other.evaluate(k % 2 ? first : same_motion, verdict);
    reused.push_back(every_other.last_result().reused_f);
  }
  EXPECT_EQ(reused, (std::vector<bool>{false, true, false, true, false}));
}

TEST(EpipolarFilter, OptionsAndInputAreChecked) {
  EpipolarOptions o;
  o.threshold_px = 0;
  EXPECT_EQ(o.validate(), "threshold_px = 0 must be > 0");
  o = EpipolarOptions();
  o.min_matches = 5;
  EXPECT_EQ(o.validate(), "min_matches = 5 is below the minimum 8");
  EXPECT_THROW(EpipolarFilter{o}, std::invalid_argument);
  o = EpipolarOptions();
  o.reuse_sigmas = -1;
  EXPECT_EQ(o.validate(), "reuse_sigmas = -1 is below the minimum 0");
  o = EpipolarOptions();
  o.full_search_every = 0;
  EXPECT_EQ(o.validate(), "full_search_every = 0 is below the minimum 1");
  FeatureFilterInput in = two_view_input(make_two_view(20, {0.1, 0, 0}, 1, 1),
                                         std::vector<Eigen::Vector2d>(20, Eigen::Vector2d::Zero()), 0, 1);
  in.previous_pixel.pop_back();
  EpipolarFilter filter(EpipolarOptions{});
  FeatureFilterVerdict verdict;
  try {
    filter.evaluate(in, verdict);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "epipolar filter: previous_pixel has 19 entries for 20 keypoints");
  }
}

TEST(EpipolarFilter, MadeFromPipelineParameters) {
  const auto sel = parse_feature_filter_params({"epipolar"}, {"epipolar.threshold_px=2", "epipolar.model=fundamental"});
  auto filter = make_feature_filter("epipolar", sel[0].params);
  ASSERT_NE(dynamic_cast<EpipolarFilter*>(filter.get()), nullptr);
  // 1.5 px across the line: dynamic at the default 1 px, static at 2 px.
  const auto v = make_two_view(100, {0.12, 0.03, 0.05}, 4.0, 11);
  std::vector<Eigen::Vector2d> shift(v.points.size(), Eigen::Vector2d::Zero());
  shift[0] = 1.5 * testing::epipolar_normal(v, 0);
  const FeatureFilterInput in = two_view_input(v, shift, 0.0, 12);
  std::vector<std::uint8_t> strict(in.keypoints.size(), 0), loose(in.keypoints.size(), 0);
  EpipolarOptions o;
  o.model = EpipolarOptions::Model::kFundamental;
  EpipolarFilter(o).classify(in, strict);
  filter->classify(in, loose);
  EXPECT_EQ(strict[0], 1);
  EXPECT_EQ(loose[0], 0);
}

// The synthetic endoscope with two moving instruments, a third of a second
// between the views (the instruments move 7-35 px): instrument features whose
// motion has more than 3 px across the true epipolar line are rejected,
// tissue features are not.
TEST(EpipolarFilter, SyntheticInstrumentsAgainstGroundTruth) {
  int detectable = 0, detected = 0, statics = 0, false_alarms = 0;
  for (const auto& pair : testing::shared_pairs(10)) {
    EpipolarFilter filter(EpipolarOptions{});
    FeatureFilterVerdict verdict;
    filter.evaluate(pair->input, verdict);
    ASSERT_TRUE(filter.last_result().estimated);
    for (std::size_t i = 0; i < pair->truth.size(); ++i) {
      if (!verdict.tested[i]) continue;
      if (pair->truth[i] == testing::kStatic) {
        ++statics;
        false_alarms += verdict.dynamic[i];
      } else if (pair->truth[i] == testing::kDynamic && pair->epipolar_motion_px[i] > 3.0) {
        ++detectable;
        detected += verdict.dynamic[i];
      }
    }
  }
  ASSERT_GT(detectable, 50);
  ASSERT_GT(statics, 2000);
  EXPECT_GE(static_cast<double>(detected) / detectable, 0.9) << detected << "/" << detectable;
  EXPECT_LT(static_cast<double>(false_alarms) / statics, 0.03) << false_alarms << "/" << statics;
}

}  // namespace
}  // namespace mspipe::slam
