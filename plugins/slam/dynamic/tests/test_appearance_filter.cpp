#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "dynamic/appearance_filter.hpp"
#include "dynamic/filter_catalog.hpp"
#include "synthetic_filter_input.hpp"

namespace mspipe::slam {
namespace {

cv::Mat noise_texture(int w, int h, std::uint64_t seed) {
  cv::Mat img(h, w, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(img, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.5);
  cv::normalize(img, img, 20, 235, cv::NORM_MINMAX);
  return img;
}

TEST(AppearanceFilter, PatchDifferenceOfEquation72) {
  const cv::Mat a = noise_texture(200, 200, 1), b = noise_texture(200, 200, 2);
  const Eigen::Matrix2d I = Eigen::Matrix2d::Identity();
  const Eigen::Vector2d p(100, 100);
  EXPECT_NEAR(patch_difference(a, p, a, p, I, 4, 2, 4.0), 0.0, 1e-5);
  // A projection 2 px off is absorbed by the shift search; a fractional part
  // is left (this texture is blurred noise, sharper than tissue).
  EXPECT_LT(patch_difference(a, p, a, p + Eigen::Vector2d(2, -1), I, 4, 2, 4.0), 1e-5);
  EXPECT_LT(patch_difference(a, p, a, p + Eigen::Vector2d(1.6, -1.2), I, 4, 2, 4.0), 0.3);
  EXPECT_GT(patch_difference(a, p, a, p + Eigen::Vector2d(1.6, -1.2), I, 4, 0, 4.0), 0.5);
  // Another texture: about 1.1 (two unrelated unit-variance patches).
  EXPECT_GT(patch_difference(a, p, b, p, I, 4, 2, 4.0), 0.7);
  // Brightness and contrast changes are normalised away.
  cv::Mat brighter;
  a.convertTo(brighter, CV_8UC1, 0.7, 40);
  EXPECT_LT(patch_difference(a, p, brighter, p, I, 4, 2, 4.0), 0.1);
  // Windows leaving an image, or a degenerate warp: no verdict.
  EXPECT_TRUE(std::isnan(patch_difference(a, Eigen::Vector2d(3, 3), a, p, I, 4, 2, 4.0)));
  EXPECT_TRUE(std::isnan(patch_difference(a, p, a, Eigen::Vector2d(196, 100), I, 4, 2, 4.0)));
  EXPECT_TRUE(std::isnan(patch_difference(a, p, a, p, 0.01 * I, 4, 2, 4.0)));
}

// A view scaled by 1.3 and turned by 25 degrees: with the true affine warp the
// patches agree; without it they do not.
TEST(AppearanceFilter, AffineWarpBetweenViews) {
  const cv::Mat a = noise_texture(300, 300, 3);
  const double s = 1.3, angle = 25 * M_PI / 180;
  Eigen::Matrix2d A;
  A << s * std::cos(angle), -s * std::sin(angle), s * std::sin(angle), s * std::cos(angle);
  const Eigen::Vector2d c(150, 150), t(12, -7);
  // current(x) = a(A^-1 (x - c - t) + c): a point p of `a` appears at c + t + A (p - c).
  const Eigen::Matrix2d Ai = A.inverse();
  const Eigen::Vector2d off = c - Ai * (c + t);
  cv::Mat M = (cv::Mat_<double>(2, 3) << Ai(0, 0), Ai(0, 1), off.x(), Ai(1, 0), Ai(1, 1), off.y());
  cv::Mat current;
  cv::warpAffine(a, current, M, a.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
  const Eigen::Vector2d p(140, 160);
  const Eigen::Vector2d q = c + t + A * (p - c);
  EXPECT_LT(patch_difference(a, p, current, q, A, 5, 1, 4.0), 0.3);
  EXPECT_GT(patch_difference(a, p, current, q, Eigen::Matrix2d::Identity(), 5, 1, 4.0), 0.6);
}

TEST(AppearanceFilter, HistogramCorrelation) {
  const cv::Mat a = noise_texture(120, 100, 4);
  EXPECT_NEAR(histogram_correlation(a, a, 64), 1.0, 1e-12);
  cv::Mat darker;
  a.convertTo(darker, CV_8UC1, 0.5);
  EXPECT_LT(histogram_correlation(a, darker, 64), 0.5);
  EXPECT_THROW(histogram_correlation(a, cv::Mat(), 64), std::invalid_argument);
}

// Tissue map points covered by a pasted patch of other texture (an occluder)
// are flagged; the untouched tissue is not. Ground truth from the renderer.
TEST(AppearanceFilter, OccludedTissuePointsAgainstGroundTruth) {
  const auto& pairs = testing::shared_pairs(3);
  int occluded = 0, detected = 0, statics = 0, false_alarms = 0;
  for (const auto& shared : pairs) {
    FeatureFilterInput in = shared->input;  // a copy: its grey image gets occluders
    in.grey = in.grey.clone();
    const cv::Mat source = in.grey.clone();
    std::vector<int> truth(in.keypoints.size(), testing::kUnknown);
    cv::Mat touched(in.grey.size(), CV_8UC1, cv::Scalar(0));
    std::mt19937_64 rng(5);
    std::uniform_int_distribution<int> pick_x(20, in.grey.cols - 41), pick_y(20, in.grey.rows - 41);
    int pasted = 0;
    for (std::size_t i = 0; i < in.keypoints.size() && pasted < 40; i += 7) {
      if (shared->truth[i] != testing::kStatic || !in.has_map_point[i]) continue;
      const int x = static_cast<int>(std::lround(in.keypoints[i].pt.x)) - 10;
      const int y = static_cast<int>(std::lround(in.keypoints[i].pt.y)) - 10;
      if (x < 0 || y < 0 || x + 21 > in.grey.cols || y + 21 > in.grey.rows) continue;
      if (cv::countNonZero(touched(cv::Rect(x - 10 < 0 ? 0 : x - 10, y - 10 < 0 ? 0 : y - 10, 41, 41) &
                                   cv::Rect(0, 0, in.grey.cols, in.grey.rows))) > 0)
        continue;
      source(cv::Rect(pick_x(rng), pick_y(rng), 21, 21)).copyTo(in.grey(cv::Rect(x, y, 21, 21)));
      touched(cv::Rect(x, y, 21, 21)).setTo(255);
      truth[i] = testing::kDynamic;
      ++pasted;
    }
    // Tissue far from every occluder stays static in the truth.
    cv::Mat near;
    cv::dilate(touched, near, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(21, 21)));
    for (std::size_t i = 0; i < in.keypoints.size(); ++i)
      if (truth[i] == testing::kUnknown && shared->truth[i] == testing::kStatic &&
          !near.at<std::uint8_t>(cvRound(in.keypoints[i].pt.y), cvRound(in.keypoints[i].pt.x)))
        truth[i] = testing::kStatic;
    AppearanceOptions o;
    o.correlation_threshold = 1.0;  // check every frame
    AppearanceFilter filter(o);
    FeatureFilterVerdict verdict;
    filter.evaluate(in, verdict);
    const auto s = testing::rejection_stats(truth, verdict.dynamic, &verdict.tested);
    occluded += s.dynamic;
    detected += s.dynamic_rejected;
    statics += s.statics;
    false_alarms += s.static_rejected;
  }
  ASSERT_GT(occluded, 60);
  ASSERT_GT(statics, 400);
  EXPECT_GE(static_cast<double>(detected) / occluded, 0.9) << detected << "/" << occluded;
  EXPECT_LT(static_cast<double>(false_alarms) / statics, 0.02) << false_alarms << "/" << statics;
}

// Moving instruments a third of a second apart. The shafts are untextured,
// so a point that slid along its own shaft looks unchanged: the filter sees
// the motion that changes a patch (below the geometric filters' recall), and
// leaves the tissue alone.
TEST(AppearanceFilter, SyntheticInstrumentsAgainstGroundTruth) {
  int dynamic = 0, detected = 0, statics = 0, false_alarms = 0;
  for (const auto& pair : testing::shared_pairs(10)) {
    AppearanceFilter filter(AppearanceOptions{});
    FeatureFilterVerdict verdict;
    filter.evaluate(pair->input, verdict);
    ASSERT_TRUE(filter.last_result().scene_changed);
    EXPECT_TRUE(filter.last_result().correlation.empty()) << "K = 1 checks every frame without histograms";
    const auto s = testing::rejection_stats(pair->truth, verdict.dynamic, &verdict.tested);
    dynamic += s.dynamic;
    detected += s.dynamic_rejected;
    statics += s.statics;
    false_alarms += s.static_rejected;
  }
  ASSERT_GT(dynamic, 100);
  EXPECT_GE(static_cast<double>(detected) / dynamic, 0.4) << detected << "/" << dynamic;
  EXPECT_LT(static_cast<double>(false_alarms) / statics, 0.02) << false_alarms << "/" << statics;
}

TEST(AppearanceFilter, SceneChangeTestGatesTheCheck) {
  const auto& pair = testing::shared_pairs(3).front();
  AppearanceOptions o;
  o.correlation_threshold = -1.0;  // no correlation is below -1: the scene never changed
  AppearanceFilter never(o);
  FeatureFilterVerdict verdict;
  never.evaluate(pair->input, verdict);
  EXPECT_FALSE(never.last_result().scene_changed);
  ASSERT_EQ(never.last_result().correlation.size(), 1u);
  EXPECT_GT(never.last_result().correlation[0], 0.99);
  for (std::uint8_t t : verdict.tested) EXPECT_EQ(t, 0);
  o.correlation_threshold = 1.0;
  AppearanceFilter always(o);
  always.evaluate(pair->input, verdict);
  EXPECT_TRUE(always.last_result().scene_changed);
  int tested = 0;
  for (std::uint8_t t : verdict.tested) tested += t;
  EXPECT_GT(tested, 500);
  // No reference keyframe: nothing to compare with.
  FeatureFilterInput alone = pair->input;
  alone.references.clear();
  always.evaluate(alone, verdict);
  for (std::uint8_t t : verdict.tested) EXPECT_EQ(t, 0);
}

TEST(AppearanceFilter, OptionsAreCheckedAndMadeFromParameters) {
  AppearanceOptions o;
  o.patch_radius = 0;
  EXPECT_EQ(o.validate(), "patch_radius = 0 is outside [1, 15]");
  o = AppearanceOptions();
  o.correlation_threshold = 1.5;
  EXPECT_EQ(o.validate(), "correlation_threshold = 1.5 is outside [-1, 1]");
  EXPECT_THROW(AppearanceFilter{o}, std::invalid_argument);
  const auto sel = parse_feature_filter_params({"appearance"}, {"appearance.patch_radius=3", "appearance.pose=pnp"});
  EXPECT_NE(dynamic_cast<AppearanceFilter*>(make_feature_filter("appearance", sel[0].params).get()), nullptr);
  FeatureFilterInput in = testing::shared_pairs(3).front()->input;
  in.grey = cv::Mat();
  AppearanceFilter filter(AppearanceOptions{});
  FeatureFilterVerdict verdict;
  EXPECT_THROW(filter.evaluate(in, verdict), std::invalid_argument);
}

}  // namespace
}  // namespace mspipe::slam
