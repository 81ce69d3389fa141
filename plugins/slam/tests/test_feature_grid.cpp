#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "pinhole_test_camera.hpp"
#include "tracking/slam_frame.hpp"

namespace mspipe::slam {
namespace {

// The definition in_area implements: box test, octave range (-1 unbounded), ascending.
std::vector<int> brute_force(const std::vector<cv::KeyPoint>& keys, const SlamCamera& cam, float x, float y, float r,
                             int min_level, int max_level) {
  std::vector<int> out;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const cv::KeyPoint& k = keys[i];
    if (!cam.in_image(k.pt.x, k.pt.y)) continue;  // outside the bounds: never bucketed
    if (min_level > 0 && k.octave < min_level) continue;
    if (max_level >= 0 && k.octave > max_level) continue;
    if (std::fabs(k.pt.x - x) < r && std::fabs(k.pt.y - y) < r) out.push_back(static_cast<int>(i));
  }
  return out;
}

TEST(FeatureGrid, InAreaEqualsTheBruteForceSearch) {
  const SlamCamera cam = make_slam_camera(testing::pinhole_test_model(), 0.0, 40.0);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> ux(0.0f, 639.9f), uy(0.0f, 479.9f), ur(0.5f, 80.0f);
  std::uniform_int_distribution<int> octave(0, 7);
  std::vector<cv::KeyPoint> keys;
  for (int i = 0; i < 3000; ++i) keys.emplace_back(cv::Point2f(ux(rng), uy(rng)), 7.0f, -1.0f, 0.0f, octave(rng));
  // Several keypoints on one pixel, and one outside the image (never returned).
  for (int i = 0; i < 4; ++i) keys.emplace_back(cv::Point2f(100.0f, 100.0f), 7.0f, -1.0f, 0.0f, i);
  keys.emplace_back(cv::Point2f(700.0f, 100.0f), 7.0f, -1.0f, 0.0f, 0);
  FeatureGrid grid;
  grid.build(keys, cam);
  std::vector<int> reused;
  int found = 0;
  for (int q = 0; q < 2000; ++q) {
    // Query points also off the image: the search clamps to the grid.
    const float x = ux(rng) * 1.2f - 64.0f, y = uy(rng) * 1.2f - 48.0f, r = ur(rng);
    const int lo = octave(rng) - 1, hi = q % 3 == 0 ? -1 : lo + 2;
    const std::vector<int> expected = brute_force(keys, cam, x, y, r, lo, hi);
    ASSERT_EQ(grid.in_area(x, y, r, lo, hi), expected) << "query " << q << " at (" << x << ", " << y << ") r " << r;
    grid.in_area(x, y, r, lo, hi, reused);
    ASSERT_EQ(reused, expected);
    found += static_cast<int>(expected.size());
  }
  EXPECT_GT(found, 2000);  // the queries did find keypoints
  EXPECT_EQ(grid.in_area(100.0f, 100.0f, 0.5f).size(), 4u);
  EXPECT_TRUE(grid.in_area(100.0f, 100.0f, -3.0f).empty());   // a negative radius finds nothing
  EXPECT_TRUE(grid.in_area(5000.0f, 100.0f, 10.0f).empty());  // far off the image
  EXPECT_TRUE(grid.in_area(1e30f, -1e30f, 1e29f).empty());    // no int overflow
  EXPECT_TRUE(grid.in_area(std::nanf(""), 100.0f, 10.0f).empty());
  EXPECT_TRUE(FeatureGrid().in_area(100.0f, 100.0f, 10.0f).empty());  // never built
}

}  // namespace
}  // namespace mspipe::slam
