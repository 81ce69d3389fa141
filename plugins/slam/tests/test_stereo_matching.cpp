#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "features/orb_extractor.hpp"
#include "features/stereo_matching.hpp"
#include "synthetic_endoscope.hpp"

namespace mspipe::slam {
namespace {

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// A textured image and the same image shifted left by a known sub-pixel
// disparity: every match must recover that disparity.
TEST(StereoMatching, RecoversAKnownSubPixelDisparity) {
  cv::Mat noise(480, 640, CV_8UC1);
  cv::RNG rng(7);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::Mat left;
  cv::GaussianBlur(noise, left, cv::Size(0, 0), 2.0);
  cv::normalize(left, left, 0, 255, cv::NORM_MINMAX);
  const double disparity = 23.4;
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, -disparity, 0, 1, 0);
  cv::Mat right;
  cv::warpAffine(left, right, shift, left.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT);

  const OrbExtractor extractor(OrbExtractorOptions{});
  const OrbFeatures l = extractor.extract(left), r = extractor.extract(right);
  const double fx = 500.0, bf = 0.05 * fx;
  const StereoMatches m = match_stereo(left, right, l.keypoints, l.descriptors, r.keypoints, r.descriptors,
                                       extractor.scale_factors(), fx, bf);
  ASSERT_GT(m.matched, 300);
  std::vector<double> errors;
  for (std::size_t i = 0; i < l.keypoints.size(); ++i) {
    if (m.right_u[i] < 0) continue;
    const double d = l.keypoints[i].pt.x - m.right_u[i];
    errors.push_back(std::fabs(d - disparity));
    EXPECT_NEAR(m.depth[i], bf / d, 1e-4);
  }
  EXPECT_LT(median(errors), 0.25);  // sub-pixel (SAD + parabola locks towards integers by up to ~0.2 px)
  const auto within = std::count_if(errors.begin(), errors.end(), [](double e) { return e < 1.0; });
  EXPECT_GT(static_cast<double>(within) / static_cast<double>(errors.size()), 0.97);
}

// On the synthetic stereo endoscope the stereo depth must agree with the
// rendered depth.
TEST(StereoMatching, MatchesRenderedDepthOnTheSyntheticEndoscope) {
  synthetic::SyntheticEndoscopeOptions o = synthetic::SyntheticEndoscopeOptions::ideal();
  o.stereo = true;
  o.instruments = 0;
  o.tof = false;
  const synthetic::SyntheticEndoscope scene(o);
  const synthetic::SyntheticSample s = scene.render(10);
  cv::Mat left, right;
  cv::cvtColor(s.frame.image, left, cv::COLOR_BGR2GRAY);
  cv::cvtColor(s.frame.right, right, cv::COLOR_BGR2GRAY);
  const OrbExtractor extractor(OrbExtractorOptions{});
  const OrbFeatures l = extractor.extract(left), r = extractor.extract(right);
  const double fx = s.frame.camera.fx, bf = s.frame.T_left_right.translation().x() * fx;
  ASSERT_GT(bf, 0);
  const StereoMatches m = match_stereo(left, right, l.keypoints, l.descriptors, r.keypoints, r.descriptors,
                                       extractor.scale_factors(), fx, bf);
  ASSERT_GT(m.matched, 200);
  std::vector<double> relative;
  for (std::size_t i = 0; i < l.keypoints.size(); ++i) {
    if (m.depth[i] < 0) continue;
    const int u = static_cast<int>(std::lround(l.keypoints[i].pt.x)),
              v = static_cast<int>(std::lround(l.keypoints[i].pt.y));
    // The rendered depth nearest to the estimate within +-1 px (the keypoint's
    // position is uncertain by about a pixel, and surfaces have edges).
    double best = std::numeric_limits<double>::infinity();
    for (int dv = -1; dv <= 1; ++dv)
      for (int du = -1; du <= 1; ++du) {
        const int uu = std::clamp(u + du, 0, s.frame.depth.cols - 1),
                  vv = std::clamp(v + dv, 0, s.frame.depth.rows - 1);
        const float truth = s.frame.depth.at<float>(vv, uu);
        if (truth > 0) best = std::min(best, static_cast<double>(std::fabs(m.depth[i] - truth) / truth));
      }
    if (std::isfinite(best)) relative.push_back(best);
  }
  ASSERT_GT(relative.size(), 200u);
  EXPECT_LT(median(relative), 0.005);
  const auto good = std::count_if(relative.begin(), relative.end(), [](double e) { return e < 0.03; });
  EXPECT_GT(static_cast<double>(good) / static_cast<double>(relative.size()), 0.9);
}

TEST(StereoMatching, DepthImageGivesRightCoordinates) {
  cv::Mat depth(10, 10, CV_32FC1, cv::Scalar(0));
  depth.at<float>(2, 3) = 2.0f;
  depth.at<float>(5, 5) = std::numeric_limits<float>::quiet_NaN();
  std::vector<cv::KeyPoint> keys{cv::KeyPoint(3.2f, 2.4f, 7), cv::KeyPoint(5, 5, 7), cv::KeyPoint(8, 8, 7),
                                 cv::KeyPoint(30, 30, 7)};
  std::vector<cv::KeyPoint> keys_un = keys;
  keys_un[0].pt.x = 3.5f;  // undistorted position differs from the raw one
  const StereoMatches m = depth_to_stereo(depth, keys, keys_un, 40.0);
  EXPECT_EQ(m.matched, 1);
  EXPECT_FLOAT_EQ(m.depth[0], 2.0f);
  EXPECT_FLOAT_EQ(m.right_u[0], 3.5f - 20.0f);
  for (int i = 1; i < 4; ++i) {
    EXPECT_LT(m.depth[static_cast<std::size_t>(i)], 0);
    EXPECT_LT(m.right_u[static_cast<std::size_t>(i)], 0);
  }
}

TEST(StereoMatching, OptionsNameTheBadField) {
  StereoMatchingOptions o;
  EXPECT_EQ(o.validate(), "");
  o.patch_radius = 0;
  EXPECT_NE(o.validate().find("patch_radius = 0"), std::string::npos);
  EXPECT_THROW(
      match_stereo(cv::Mat(10, 10, CV_8UC1), cv::Mat(10, 12, CV_8UC1), {}, cv::Mat(), {}, cv::Mat(), {1.0f}, 100, 10),
      std::invalid_argument);
}

}  // namespace
}  // namespace mspipe::slam
