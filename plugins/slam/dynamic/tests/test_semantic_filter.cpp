#include <gtest/gtest.h>

#include <random>

#include <opencv2/imgproc.hpp>

#include "dynamic/filter_catalog.hpp"
#include "dynamic/semantic_filter.hpp"
#include "synthetic_filter_input.hpp"

namespace mspipe::slam {
namespace {

FeatureFilterInput input_with(const Frame& frame, const std::vector<cv::Point2f>& points) {
  FeatureFilterInput in;
  in.frame = &frame;
  in.camera.width = frame.image.cols;
  in.camera.height = frame.image.rows;
  in.camera.fx = in.camera.fy = 100;
  for (const auto& p : points) in.keypoints.emplace_back(p, 7.f);
  in.resize_to_keypoints();
  return in;
}

// Labels 5 in one square, 9 in another; a mask in a third; features inside,
// on the outline, and away.
TEST(SemanticFilter, ClassesMaskDilationAndObjects) {
  Frame frame;
  frame.image = cv::Mat(100, 200, CV_8UC1, cv::Scalar(0));
  frame.labels = cv::Mat(100, 200, CV_8UC1, cv::Scalar(0));
  frame.labels(cv::Rect(10, 10, 30, 30)).setTo(5);
  frame.labels(cv::Rect(60, 10, 30, 30)).setTo(9);
  frame.mask = cv::Mat(100, 200, CV_8UC1, cv::Scalar(0));
  frame.mask(cv::Rect(120, 50, 30, 30)).setTo(255);
  const FeatureFilterInput in = input_with(frame, {{20, 20}, {70, 20}, {130, 60}, {42, 20}, {180, 90}, {39.4f, 20}});
  SemanticOptions o;
  o.classes = {5};
  o.use_mask = true;
  o.dilation_px = 0;
  SemanticFilter filter(o);
  FeatureFilterVerdict v;
  filter.evaluate(in, v);
  EXPECT_EQ(v.dynamic, (std::vector<std::uint8_t>{1, 0, 1, 0, 0, 1}));
  EXPECT_EQ(v.tested, (std::vector<std::uint8_t>(6, 1)));
  ASSERT_EQ(v.num_objects, 2);
  EXPECT_EQ(v.object[1], -1);
  EXPECT_NE(v.object[0], v.object[2]);
  EXPECT_EQ(v.object[0], v.object[5]);
  // Dilation by 3 px reaches the feature 2 px outside the first square.
  o.dilation_px = 3;
  SemanticFilter dilated(o);
  dilated.evaluate(in, v);
  EXPECT_EQ(v.dynamic[3], 1);
  EXPECT_EQ(v.dynamic[1], 0);
  // Both classes, no mask.
  o.classes = {5, 9};
  o.use_mask = false;
  o.dilation_px = 0;
  SemanticFilter classes(o);
  classes.evaluate(in, v);
  EXPECT_EQ(v.dynamic, (std::vector<std::uint8_t>{1, 1, 0, 0, 0, 1}));
  // 16-bit labels.
  frame.labels.convertTo(frame.labels, CV_16UC1);
  frame.labels(cv::Rect(150, 0, 10, 10)).setTo(1000);
  o.classes = {1000};
  SemanticFilter wide(o);
  const FeatureFilterInput in16 = input_with(frame, {{155, 5}, {20, 20}});
  wide.evaluate(in16, v);
  EXPECT_EQ(v.dynamic, (std::vector<std::uint8_t>{1, 0}));
}

TEST(SemanticFilter, NothingToUseGivesNoVerdictAndBadImagesAreNamed) {
  Frame frame;
  frame.image = cv::Mat(50, 50, CV_8UC1, cv::Scalar(0));
  const FeatureFilterInput in = input_with(frame, {{10, 10}});
  SemanticFilter filter(SemanticOptions{});
  FeatureFilterVerdict v;
  filter.evaluate(in, v);
  EXPECT_EQ(v.tested[0], 0);
  EXPECT_TRUE(v.object.empty());
  frame.labels = cv::Mat(40, 50, CV_8UC1, cv::Scalar(1));
  try {
    filter.evaluate(input_with(frame, {{10, 10}}), v);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "semantic filter: labels are 50x40, the image 50x50");
  }
  frame.labels = cv::Mat(50, 50, CV_32FC1, cv::Scalar(1));
  EXPECT_THROW(filter.evaluate(input_with(frame, {{10, 10}}), v), std::invalid_argument);
  SemanticOptions o;
  o.classes = {70000};
  EXPECT_EQ(o.validate(), "classes contains 70000, outside [0, 65535]");
}

// The synthetic endoscope: the instrument label (Table 7.1 id 1) and the
// instrument mask each reject every instrument feature and no tissue feature
// farther than the dilation.
TEST(SemanticFilter, SyntheticInstrumentsAgainstGroundTruth) {
  for (const char* source : {"semantic.use_mask=false", "semantic.classes=[]"}) {
    const auto sel = parse_feature_filter_params({"semantic"}, {source});
    auto filter = make_feature_filter("semantic", sel[0].params);
    int dynamic = 0, detected = 0, statics = 0, false_alarms = 0;
    for (const auto& pair : testing::shared_pairs(3)) {
      std::vector<std::uint8_t> verdict(pair->input.keypoints.size(), 0);
      filter->classify(pair->input, verdict);
      const auto s = testing::rejection_stats(pair->truth, verdict);
      dynamic += s.dynamic;
      detected += s.dynamic_rejected;
      statics += s.statics;
      false_alarms += s.static_rejected;
    }
    ASSERT_GT(dynamic, 100) << source;
    EXPECT_EQ(detected, dynamic) << source;
    EXPECT_EQ(false_alarms, 0) << source << " over " << statics;
  }
}

// Without objects wanted (a union) the filter looks at the keypoints'
// neighbourhoods alone: the same verdicts as the whole dilated region, for
// blobs of labels and mask, keypoints up to the border, every dilation.
TEST(SemanticFilter, KeypointPathAgreesWithTheRegion) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> ux(-0.4f, 159.4f), uy(-0.4f, 119.4f);
  for (int type : {CV_8UC1, CV_16UC1}) {
    Frame frame;
    frame.image = cv::Mat(120, 160, CV_8UC1, cv::Scalar(0));
    frame.labels = cv::Mat(120, 160, type, cv::Scalar(0));
    frame.mask = cv::Mat(120, 160, CV_8UC1, cv::Scalar(0));
    for (int b = 0; b < 12; ++b) {
      const cv::Point c(static_cast<int>(ux(rng)), static_cast<int>(uy(rng)));
      cv::circle(frame.labels, c, 2 + b % 7, cv::Scalar(b % 3 == 0 ? 1 : 4), cv::FILLED);
      if (b % 4 == 0) cv::circle(frame.mask, c + cv::Point(9, 5), 3, cv::Scalar(255), cv::FILLED);
    }
    std::vector<cv::Point2f> points;
    for (int i = 0; i < 2000; ++i) points.emplace_back(ux(rng), uy(rng));
    const FeatureFilterInput in = input_with(frame, points);
    for (bool mask : {false, true})
      for (int dilation : {0, 1, 2, 3, 6}) {
        SemanticOptions o;
        o.classes = {1, 7};
        o.use_mask = mask;
        o.dilation_px = dilation;
        SemanticFilter filter(o);
        FeatureFilterVerdict with_objects, without;
        without.want_objects = false;
        filter.evaluate(in, with_objects);
        filter.evaluate(in, without);
        ASSERT_EQ(with_objects.dynamic.size(), points.size());
        EXPECT_EQ(without.dynamic, with_objects.dynamic)
            << "type " << type << " mask " << mask << " dilation " << dilation;
        EXPECT_EQ(without.tested, with_objects.tested);
        EXPECT_TRUE(without.object.empty());
        int dynamic = 0;
        for (std::uint8_t d : without.dynamic) dynamic += d;
        EXPECT_GT(dynamic, 20) << "the scene has dynamic pixels to find";
      }
  }
}

}  // namespace
}  // namespace mspipe::slam
