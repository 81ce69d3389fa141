#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "features/orb_extractor.hpp"
#include "synthetic_endoscope.hpp"

namespace mspipe::slam {
namespace {

// Rendered frames (instruments and ToF off), the scenes built once per seed.
cv::Mat synthetic_grey(std::uint64_t seed = 1, std::uint64_t frame = 0) {
  static std::map<std::uint64_t, std::unique_ptr<synthetic::SyntheticEndoscope>> scenes;
  auto& scene = scenes[seed];
  if (!scene) {
    synthetic::SyntheticEndoscopeOptions o = synthetic::SyntheticEndoscopeOptions::ideal();
    o.seed = seed;
    o.instruments = 0;
    o.tof = false;
    scene = std::make_unique<synthetic::SyntheticEndoscope>(o);
  }
  cv::Mat grey;
  cv::cvtColor(scene->render(frame).frame.image, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

std::string real_image_path() { return std::string(MSPIPE_SHARED_DATA) + "/slambook/rgbd_5frames/color/1.png"; }

// Fraction of the cells of a cols x rows grid holding at least one keypoint.
double occupied_fraction(const std::vector<cv::KeyPoint>& keys, const cv::Size& size, int cols, int rows) {
  std::vector<int> hit(static_cast<std::size_t>(cols * rows), 0);
  for (const auto& k : keys) {
    const int c = std::min(cols - 1, static_cast<int>(k.pt.x * cols / size.width));
    const int r = std::min(rows - 1, static_cast<int>(k.pt.y * rows / size.height));
    hit[r * cols + c] = 1;
  }
  return static_cast<double>(std::count(hit.begin(), hit.end(), 1)) / hit.size();
}

bool on_mask(const cv::Mat& mask, const cv::KeyPoint& k) {
  const int u = std::min(mask.cols - 1, static_cast<int>(std::lround(k.pt.x)));
  const int v = std::min(mask.rows - 1, static_cast<int>(std::lround(k.pt.y)));
  return mask.at<std::uint8_t>(v, u) != 0;
}

void expect_well_formed(const OrbFeatures& f, const OrbExtractor& extractor, const cv::Size& size) {
  ASSERT_EQ(f.descriptors.rows, static_cast<int>(f.keypoints.size()));
  if (f.keypoints.empty()) return;
  EXPECT_EQ(f.descriptors.cols, 32);
  EXPECT_EQ(f.descriptors.type(), CV_8U);
  for (const auto& k : f.keypoints) {
    ASSERT_GE(k.octave, 0);
    ASSERT_LT(k.octave, extractor.options().num_levels);
    const float s = extractor.scale_factors()[k.octave];
    EXPECT_GE(k.pt.x, 0.f);
    EXPECT_GE(k.pt.y, 0.f);
    EXPECT_LT(k.pt.x, size.width);
    EXPECT_LT(k.pt.y, size.height);
    EXPECT_FLOAT_EQ(k.size, 31.f * s);
    EXPECT_GE(k.angle, 0.f);
    EXPECT_LT(k.angle, 360.f);
    EXPECT_GE(k.response, extractor.options().min_fast_threshold);
  }
}

TEST(OrbExtractor, OptionsValidateNamesFieldValueAndBound) {
  OrbExtractorOptions o;
  EXPECT_EQ(o.validate(), "");
  o.num_features = 0;
  EXPECT_EQ(o.validate(), "num_features = 0: must be > 0");
  o = {};
  o.scale_factor = 1.0;
  EXPECT_EQ(o.validate(), "scale_factor = 1: must be > 1");
  o = {};
  o.min_fast_threshold = 25;
  EXPECT_EQ(o.validate(), "min_fast_threshold = 25: must be in [1, fast_threshold]");
  o = {};
  o.cell_size = 4;
  EXPECT_EQ(o.validate(), "cell_size = 4: must be >= 8");
  EXPECT_THROW(OrbExtractor{o}, std::invalid_argument);
}

TEST(OrbExtractor, LevelScalesAndSigmas) {
  const OrbExtractor e{OrbExtractorOptions{}};
  ASSERT_EQ(e.scale_factors().size(), 8u);
  for (int l = 0; l < 8; ++l) {
    EXPECT_NEAR(e.scale_factors()[l], std::pow(1.2, l), 1e-5);
    EXPECT_NEAR(e.level_sigma2()[l], std::pow(1.44, l), 1e-4);
    EXPECT_NEAR(e.inv_level_sigma2()[l] * e.level_sigma2()[l], 1.0, 1e-6);
  }
}

TEST(OrbExtractor, RejectsBadInput) {
  const OrbExtractor e{OrbExtractorOptions{}};
  EXPECT_THROW(e.extract(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(e.extract(cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(0))), std::invalid_argument);
  EXPECT_THROW(e.extract(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)), cv::Mat(240, 320, CV_8UC1, cv::Scalar(0))),
               std::invalid_argument);
  // A blank image and an image too small for any level give no features, not an error.
  EXPECT_TRUE(e.extract(cv::Mat(480, 640, CV_8UC1, cv::Scalar(128))).keypoints.empty());
  EXPECT_TRUE(e.extract(cv::Mat(20, 20, CV_8UC1, cv::Scalar(128))).keypoints.empty());
}

TEST(OrbExtractor, SyntheticFrameGivesTheTargetCountOverAllLevels) {
  const cv::Mat grey = synthetic_grey();
  ASSERT_EQ(grey.size(), cv::Size(640, 480));
  const OrbExtractor e{OrbExtractorOptions{}};
  const OrbFeatures f = e.extract(grey);
  expect_well_formed(f, e, grey.size());
  EXPECT_LE(f.keypoints.size(), 1000u);
  EXPECT_GE(f.keypoints.size(), 950u);
  EXPECT_EQ(f.rejected_by_mask, 0);
  std::vector<int> per_level(8, 0);
  for (const auto& k : f.keypoints) ++per_level[k.octave];
  for (int l = 0; l < 8; ++l) EXPECT_GT(per_level[l], 0) << "level " << l;
  // Geometric proportions: each level holds fewer than the one below it (bar the last, which takes the rest).
  for (int l = 1; l < 7; ++l) EXPECT_LT(per_level[l], per_level[l - 1]) << "level " << l;
}

TEST(OrbExtractor, RealImageGivesTheTargetCountOverAllLevels) {
  const cv::Mat grey = cv::imread(real_image_path(), cv::IMREAD_GRAYSCALE);
  if (grey.empty()) GTEST_SKIP() << "missing " << real_image_path();
  const OrbExtractor e{OrbExtractorOptions{}};
  const OrbFeatures f = e.extract(grey);
  expect_well_formed(f, e, grey.size());
  EXPECT_LE(f.keypoints.size(), 1000u);
  EXPECT_GE(f.keypoints.size(), 950u);
  std::vector<int> per_level(8, 0);
  for (const auto& k : f.keypoints) ++per_level[k.octave];
  for (int l = 0; l < 8; ++l) EXPECT_GT(per_level[l], 0) << "level " << l;
}

TEST(OrbExtractor, DeterministicIndependentOfRoiLayoutAndThreads) {
  const cv::Mat grey = synthetic_grey(3, 17);
  const OrbExtractor e{OrbExtractorOptions{}};
  const OrbFeatures a = e.extract(grey);
  // The same pixels as a non-continuous view into a larger image.
  cv::Mat big(grey.rows + 10, grey.cols + 20, CV_8UC1, cv::Scalar(0));
  grey.copyTo(big(cv::Rect(7, 3, grey.cols, grey.rows)));
  const OrbFeatures b = e.extract(big(cv::Rect(7, 3, grey.cols, grey.rows)));
  ASSERT_EQ(a.keypoints.size(), b.keypoints.size());
  for (std::size_t i = 0; i < a.keypoints.size(); ++i) {
    EXPECT_EQ(a.keypoints[i].pt, b.keypoints[i].pt);
    EXPECT_EQ(a.keypoints[i].angle, b.keypoints[i].angle);
    EXPECT_EQ(a.keypoints[i].octave, b.keypoints[i].octave);
  }
  EXPECT_EQ(cv::norm(a.descriptors, b.descriptors, cv::NORM_HAMMING), 0.0);
  // Levels run in parallel or one after the other: the same features.
  OrbExtractorOptions parallel;
  parallel.parallel = true;
  const OrbFeatures c = OrbExtractor{parallel}.extract(grey);
  ASSERT_EQ(a.keypoints.size(), c.keypoints.size());
  for (std::size_t i = 0; i < a.keypoints.size(); ++i) EXPECT_EQ(a.keypoints[i].pt, c.keypoints[i].pt);
  EXPECT_EQ(cv::norm(a.descriptors, c.descriptors, cv::NORM_HAMMING), 0.0);
}

// The quadtree spreads keypoints: more cells of a 16 x 12 grid hold one than
// with OpenCV's ORB at the same count (Harris ranking, no spreading).
TEST(OrbExtractor, SpreadsKeypointsBetterThanOpenCvOrb) {
  std::vector<std::pair<std::string, cv::Mat>> images = {{"synthetic", synthetic_grey(2, 40)}};
  const cv::Mat real = cv::imread(real_image_path(), cv::IMREAD_GRAYSCALE);
  if (!real.empty()) images.emplace_back("real", real);
  const OrbExtractor e{OrbExtractorOptions{}};
  const cv::Ptr<cv::ORB> orb = cv::ORB::create(1000);
  for (const auto& [name, grey] : images) {
    const OrbFeatures ours = e.extract(grey);
    std::vector<cv::KeyPoint> theirs;
    orb->detect(grey, theirs);
    const double a = occupied_fraction(ours.keypoints, grey.size(), 16, 12);
    const double b = occupied_fraction(theirs, grey.size(), 16, 12);
    EXPECT_GT(a, b + 0.05) << name << ": ours " << a << ", cv::ORB " << b;
    EXPECT_GT(a, 0.75) << name;
    std::printf("%s: occupied cells %.3f, cv::ORB %.3f\n", name.c_str(), a, b);
  }
}

TEST(OrbExtractor, MaskedPixelsCarryNoFeatureAndTheRejectionsAreCounted) {
  const cv::Mat grey = synthetic_grey(1, 25);
  const OrbExtractor e{OrbExtractorOptions{}};
  const OrbFeatures free = e.extract(grey);
  cv::Mat mask(grey.size(), CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(0, 0, 200, 480)).setTo(255);
  cv::circle(mask, {420, 240}, 80, cv::Scalar(1), cv::FILLED);
  int expected_rejected = 0;
  for (const auto& k : free.keypoints) expected_rejected += on_mask(mask, k) ? 1 : 0;
  ASSERT_GT(expected_rejected, 200);

  const OrbFeatures f = e.extract(grey, mask);
  expect_well_formed(f, e, grey.size());
  for (const auto& k : f.keypoints) ASSERT_FALSE(on_mask(mask, k)) << k.pt << " level " << k.octave;
  // Exactly the features the unmasked extraction keeps under the mask.
  EXPECT_EQ(f.rejected_by_mask, expected_rejected);
  // The budget goes to the usable pixels: the count stays near the target.
  EXPECT_GE(f.keypoints.size(), 900u);

  const OrbFeatures none = e.extract(grey, cv::Mat(grey.size(), CV_8UC1, cv::Scalar(0)));
  EXPECT_EQ(none.rejected_by_mask, 0);
  EXPECT_EQ(none.keypoints.size(), free.keypoints.size());
  const OrbFeatures all = e.extract(grey, cv::Mat(grey.size(), CV_8UC1, cv::Scalar(7)));
  EXPECT_TRUE(all.keypoints.empty());
  EXPECT_EQ(all.rejected_by_mask, static_cast<int>(free.keypoints.size()));
}

// Rotation and scale invariance: matching against a copy rotated by 40 degrees
// and shrunk to 0.75 finds mostly correct matches (positions predicted by the
// known warp), which needs both the orientation and the pyramid.
TEST(OrbExtractor, DescriptorsMatchAcrossARotatedScaledCopy) {
  std::vector<std::pair<std::string, cv::Mat>> images = {{"synthetic", synthetic_grey(4, 10)}};
  const cv::Mat real = cv::imread(real_image_path(), cv::IMREAD_GRAYSCALE);
  if (!real.empty()) images.emplace_back("real", real);
  const OrbExtractor e{OrbExtractorOptions{}};
  for (const auto& [name, grey] : images) {
    const cv::Point2f centre(grey.cols / 2.f, grey.rows / 2.f);
    const cv::Mat A = cv::getRotationMatrix2D(centre, 40.0, 0.75);
    cv::Mat warped;
    cv::warpAffine(grey, warped, A, grey.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
    const OrbFeatures f1 = e.extract(grey), f2 = e.extract(warped);
    ASSERT_GT(f2.keypoints.size(), 500u) << name;
    cv::BFMatcher matcher(cv::NORM_HAMMING);
    std::vector<std::vector<cv::DMatch>> knn;
    matcher.knnMatch(f1.descriptors, f2.descriptors, knn, 2);
    int accepted = 0, correct = 0;
    for (const auto& m : knn) {
      if (m.size() < 2 || m[0].distance > 0.8f * m[1].distance || m[0].distance > 64) continue;
      ++accepted;
      const cv::Point2f p = f1.keypoints[m[0].queryIdx].pt;
      const cv::Point2f predicted(
          static_cast<float>(A.at<double>(0, 0) * p.x + A.at<double>(0, 1) * p.y + A.at<double>(0, 2)),
          static_cast<float>(A.at<double>(1, 0) * p.x + A.at<double>(1, 1) * p.y + A.at<double>(1, 2)));
      const cv::Point2f d = predicted - f2.keypoints[m[0].trainIdx].pt;
      if (std::hypot(d.x, d.y) < 4.0) ++correct;
    }
    EXPECT_GT(correct, 150) << name << ": " << correct << " correct of " << accepted;
    EXPECT_GT(correct, 0.8 * accepted) << name << ": " << correct << " correct of " << accepted;
  }
}

TEST(OrbExtractor, DescriptorDistanceIsTheHammingDistance) {
  cv::Mat a(1, 32, CV_8U, cv::Scalar(0)), b(1, 32, CV_8U, cv::Scalar(0));
  EXPECT_EQ(descriptor_distance(a, b), 0);
  b.at<std::uint8_t>(0, 0) = 0xFF;
  b.at<std::uint8_t>(0, 13) = 0x81;
  b.at<std::uint8_t>(0, 31) = 0x10;
  EXPECT_EQ(descriptor_distance(a, b), 11);
  a.setTo(0xFF);
  EXPECT_EQ(descriptor_distance(a, b), 256 - 11);
  cv::RNG rng(7);
  cv::Mat x(20, 32, CV_8U), y(20, 32, CV_8U);
  rng.fill(x, cv::RNG::UNIFORM, 0, 256);
  rng.fill(y, cv::RNG::UNIFORM, 0, 256);
  for (int r = 0; r < 20; ++r)
    EXPECT_EQ(descriptor_distance(x.row(r), y.row(r)), cv::norm(x.row(r), y.row(r), cv::NORM_HAMMING));
  EXPECT_THROW(descriptor_distance(cv::Mat(1, 16, CV_8U), b), std::invalid_argument);
}

}  // namespace
}  // namespace mspipe::slam
