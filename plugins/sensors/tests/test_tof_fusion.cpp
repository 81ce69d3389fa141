// ToF+stereo fusion: a point hidden from one camera takes the other's colour.
#include <gtest/gtest.h>

#include "tof_stereo_fusion.hpp"

using namespace mspipe;
using namespace mspipe::sensors;

namespace {
CameraModel pinhole(int w, int h, double f) {
  CameraModel c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = f;
  c.cx = (w - 1) / 2.0;
  c.cy = (h - 1) / 2.0;
  return c;
}
}  // namespace

TEST(TofFusion, PointHiddenFromLeftTakesRightColour) {
  // A ToF camera at the origin sees a wall at 0.20 m. A small occluder at 0.05 m
  // sits in front of the left camera's view of the wall's centre only. The left
  // camera is 2 cm to the left of the ToF (x = -0.02), the right one 2 cm right.
  const CameraModel tof = pinhole(61, 61, 60);
  cv::Mat depth(61, 61, CV_32F, cv::Scalar(0.20f));
  // The occluder is seen by the ToF too: a patch around the pixel that looks at
  // (−0.015, 0, 0.05), i.e. on the left camera's line of sight to the wall's centre.
  const Eigen::Vector2d occ_px = tof.project(Eigen::Vector3d(-0.015, 0, 0.05));
  for (int v = -2; v <= 2; ++v)
    for (int u = -2; u <= 2; ++u)
      depth.at<float>(static_cast<int>(std::lround(occ_px.y())) + v, static_cast<int>(std::lround(occ_px.x())) + u) =
          0.05f;

  ColourCamera left, right;
  left.image = cv::Mat(121, 121, CV_8UC3, cv::Scalar(0, 0, 255));   // red
  right.image = cv::Mat(121, 121, CV_8UC3, cv::Scalar(0, 255, 0));  // green
  left.model = right.model = pinhole(121, 121, 120);
  left.T_camera_tof.translation() = Eigen::Vector3d(0.02, 0, 0);    // ToF points seen from x = -0.02
  right.T_camera_tof.translation() = Eigen::Vector3d(-0.02, 0, 0);  // from x = +0.02
  FusionOptions o;
  o.splat_radius_px = 3;
  FusionStats stats;
  const PointCloud cloud = fuse_tof_stereo(depth, tof, left, right, o, &stats);
  ASSERT_GT(stats.points, 1000u);
  EXPECT_GT(stats.from_right, 0u);  // some wall points are hidden from the left only
  EXPECT_GT(stats.from_both, stats.points / 2);
  // The wall's centre, (0, 0, 0.2) in the ToF frame = (0.02, 0, 0.2) in the left frame, is behind the
  // occluder for the left camera: it must be green (the right camera's colour), not red or a mix.
  bool found = false;
  for (const auto& p : cloud.points->points) {
    if (std::abs(p.x - 0.02f) < 1e-3f && std::abs(p.y) < 1e-3f && std::abs(p.z - 0.2f) < 1e-4f) {
      found = true;
      EXPECT_EQ(p.g, 255);
      EXPECT_EQ(p.r, 0);
    }
  }
  EXPECT_TRUE(found);
}

TEST(TofFusion, ExtrinsicsFromNumbers) {
  const auto T = transform_from_numbers({0.01, 0.02, 0.03, 0, 0, 90});
  EXPECT_NEAR((T * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(0.01, 1.02, 0.03)).norm(), 0, 1e-12);
  std::vector<double> m(16, 0.0);
  m[0] = m[5] = m[10] = m[15] = 1;
  m[3] = 5;
  EXPECT_NEAR(transform_from_numbers(m).translation().x(), 5, 1e-12);
  EXPECT_ANY_THROW(transform_from_numbers({1, 2}));
}
