#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "colour_purity.hpp"
#include "segmentation_metrics.hpp"
#include "synthetic_endoscope.hpp"

namespace mspipe::segmentation {
namespace {

cv::Mat pixel(int b, int g, int r) { return cv::Mat(1, 1, CV_8UC3, cv::Scalar(b, g, r)); }

float purity(int b, int g, int r, PurityMeasure m) { return colour_purity(pixel(b, g, r), m).at<float>(0, 0); }

TEST(ColourPurity, KnownValuesOfBothMeasures) {
  EXPECT_FLOAT_EQ(purity(100, 100, 100, PurityMeasure::kModified), 0.0f);
  EXPECT_FLOAT_EQ(purity(100, 100, 100, PurityMeasure::kStandard), 0.0f);
  EXPECT_FLOAT_EQ(purity(0, 0, 255, PurityMeasure::kModified), 1.0f);
  EXPECT_FLOAT_EQ(purity(0, 0, 255, PurityMeasure::kStandard), 1.0f);
  // A reddish tissue pixel: eq. 4.11 stretches it above eq. 4.10.
  EXPECT_FLOAT_EQ(purity(50, 50, 200, PurityMeasure::kModified), 0.75f);
  EXPECT_FLOAT_EQ(purity(50, 50, 200, PurityMeasure::kStandard), 0.5f);
  // The singularity (black) is achromatic.
  EXPECT_FLOAT_EQ(purity(0, 0, 0, PurityMeasure::kModified), 0.0f);
  EXPECT_FLOAT_EQ(purity(0, 0, 0, PurityMeasure::kStandard), 0.0f);
  EXPECT_THROW(colour_purity(cv::Mat(2, 2, CV_8UC1), PurityMeasure::kModified), std::invalid_argument);
  EXPECT_EQ(parse_purity_measure("modified"), PurityMeasure::kModified);
  EXPECT_FALSE(parse_purity_measure("hsv").has_value());
}

TEST(ColourPurity, OptionsNameTheViolatedField) {
  InstrumentSegmentationOptions o;
  EXPECT_EQ(o.validate(), "");
  o.median_px = 4;
  ASSERT_NE(o.validate(), "");
  EXPECT_NE(o.validate().find("median_px = 4"), std::string::npos);
  o = {};
  o.max_purity = 1.5;
  EXPECT_NE(o.validate().find("max_purity"), std::string::npos);
  EXPECT_THROW(segment_instruments(cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(0)), o), std::invalid_argument);
}

// Morphology and the area filter remove speckle and fill holes: a grey disc
// with a hole and scattered grey dots on red tissue comes out as the disc.
TEST(ColourPurity, CleansSpeckleAndHoles) {
  cv::Mat img(200, 200, CV_8UC3, cv::Scalar(60, 70, 190));
  cv::circle(img, {100, 100}, 40, cv::Scalar(120, 120, 125), -1);
  cv::circle(img, {100, 100}, 2, cv::Scalar(60, 70, 190), -1);  // a hole
  cv::RNG rng(5);
  for (int i = 0; i < 60; ++i) img.at<cv::Vec3b>(rng.uniform(0, 200), rng.uniform(0, 40)) = cv::Vec3b(128, 128, 128);
  cv::Mat truth = cv::Mat::zeros(img.size(), CV_8UC1);
  cv::circle(truth, {100, 100}, 40, cv::Scalar(255), -1);
  const cv::Mat mask = segment_instruments(img, {});
  const MaskScore s = score_mask(mask, truth);
  EXPECT_GT(s.iou(), 0.97);
  EXPECT_EQ(cv::countNonZero(mask(cv::Rect(0, 0, 40, 200))), 0);  // speckle gone
  EXPECT_EQ(mask.at<std::uint8_t>(100, 100), 255);                // hole closed
}

// The figure of the issue: IoU against the synthetic scene's ground-truth
// instrument mask over a sequence with moving tools.
TEST(ColourPurity, MatchesTheSyntheticInstrumentMask) {
  synthetic::SyntheticEndoscopeOptions o = synthetic::SyntheticEndoscopeOptions::ideal();
  o.width = 320;
  o.height = 240;
  o.instruments = 3;
  o.seed = 5;
  o.tof = false;
  o.gt_points = 0;
  const synthetic::SyntheticEndoscope scene(o);
  InstrumentSegmentationOptions seg;
  seg.min_area_px = 80;  // scaled to the smaller image
  seg.close_px = 5;
  seg.open_px = 3;
  MaskScore modified, standard;
  for (std::uint64_t k = 0; k < 120; k += 24) {
    const Frame f = scene.render(k).frame;
    ASSERT_GT(cv::countNonZero(f.mask), 500) << "frame " << k << " shows no instrument";
    modified += score_mask(segment_instruments(f.image, seg), f.mask);
    InstrumentSegmentationOptions s = seg;
    s.measure = PurityMeasure::kStandard;
    s.max_purity = 0.12;
    standard += score_mask(segment_instruments(f.image, s), f.mask);
  }
  EXPECT_GT(modified.iou(), 0.80);
  EXPECT_GT(standard.iou(), 0.70);
  std::printf("colour purity IoU: eq. 4.11 %.3f (P %.3f R %.3f), eq. 4.10 %.3f\n", modified.iou(), modified.precision(),
              modified.recall(), standard.iou());
}

TEST(SegmentationMetrics, MaskScoreCounts) {
  cv::Mat a = cv::Mat::zeros(10, 10, CV_8UC1), b = cv::Mat::zeros(10, 10, CV_8UC1);
  a(cv::Rect(0, 0, 5, 10)).setTo(255);  // 50 pixels
  b(cv::Rect(0, 0, 10, 4)).setTo(1);    // 40 pixels, 20 shared
  const MaskScore s = score_mask(a, b);
  EXPECT_EQ(s.true_positive, 20);
  EXPECT_EQ(s.false_positive, 30);
  EXPECT_EQ(s.false_negative, 20);
  EXPECT_EQ(s.true_negative, 30);
  EXPECT_DOUBLE_EQ(s.iou(), 20.0 / 70.0);
  EXPECT_DOUBLE_EQ(s.precision(), 0.4);
  EXPECT_DOUBLE_EQ(s.recall(), 0.5);
  EXPECT_DOUBLE_EQ(score_mask(cv::Mat::zeros(3, 3, CV_8UC1), cv::Mat::zeros(3, 3, CV_8UC1)).iou(), 1.0);
  EXPECT_THROW(score_mask(a, cv::Mat::zeros(9, 10, CV_8UC1)), std::invalid_argument);
}

TEST(SegmentationMetrics, ConfusionMatrixPerClassIou) {
  const cv::Mat truth = (cv::Mat_<std::uint8_t>(1, 6) << 0, 0, 1, 1, 2, 2);
  const cv::Mat pred = (cv::Mat_<std::uint8_t>(1, 6) << 0, 1, 1, 1, 2, 9);  // 9: outside the table
  ConfusionMatrix c(3);
  c.add(pred, truth);
  EXPECT_DOUBLE_EQ(c.iou(0), 1.0 / 2.0);
  EXPECT_DOUBLE_EQ(c.iou(1), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(c.iou(2), 1.0 / 2.0);
  EXPECT_DOUBLE_EQ(c.pixel_accuracy(), 4.0 / 6.0);
  EXPECT_DOUBLE_EQ(c.mean_iou(), (0.5 + 2.0 / 3.0 + 0.5) / 3.0);
  ConfusionMatrix d(4);
  d.add(pred, truth);
  EXPECT_TRUE(std::isnan(d.iou(3)));             // in neither
  EXPECT_DOUBLE_EQ(d.mean_iou(), c.mean_iou());  // absent classes do not count
}

}  // namespace
}  // namespace mspipe::segmentation
