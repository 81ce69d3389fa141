#include <gtest/gtest.h>

#include <cmath>

#include "rasterizer.hpp"

namespace mspipe::synthetic {
namespace {

CameraModel small_camera() {
  CameraModel c;
  c.width = 160;
  c.height = 120;
  c.fx = c.fy = 150;
  c.cx = 79.5;
  c.cy = 59.5;
  return c;
}

TEST(Rasterizer, DepthOfATiltedPlaneIsExact) {
  const CameraModel cam = small_camera();
  // A quad on the plane n.p = d, tilted, covering the whole view.
  const Eigen::Vector3f n = Eigen::Vector3f(0.2f, -0.3f, 1.0f).normalized();
  const float d = 0.1f;
  auto on_plane = [&](float x, float y) {
    const float z = (d - n.x() * x - n.y() * y) / n.z();
    return Eigen::Vector3f(x, y, z);
  };
  std::vector<Eigen::Vector3f> v = {on_plane(-0.2f, -0.2f), on_plane(0.2f, -0.2f), on_plane(0.2f, 0.2f),
                                    on_plane(-0.2f, 0.2f)};
  std::vector<Eigen::Vector3i> t = {{0, 1, 2}, {0, 2, 3}};
  RasterBuffers rb;
  rasterize(cam, v, t, rb);
  int covered = 0;
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const float z = rb.depth.at<float>(y, x);
      ASSERT_GT(z, 0.f) << "no gap at " << x << "," << y;
      ASSERT_GE(rb.tri.at<int>(y, x), 0);
      const Eigen::Vector3d p = cam.unproject(x, y, z);
      EXPECT_NEAR(n.cast<double>().dot(p), d, 1e-6);
      // Perspective-correct weights reproduce the 3-D point.
      const Eigen::Vector3i& tri = t[static_cast<std::size_t>(rb.tri.at<int>(y, x))];
      const cv::Vec2f b = rb.bary.at<cv::Vec2f>(y, x);
      const Eigen::Vector3f q = (1 - b[0] - b[1]) * v[tri[0]] + b[0] * v[tri[1]] + b[1] * v[tri[2]];
      EXPECT_LT((q.cast<double>() - p).norm(), 1e-6);
      ++covered;
    }
  }
  EXPECT_EQ(covered, cam.width * cam.height);
}

TEST(Rasterizer, NearerTriangleWinsAndEmptyPixelsAreZero) {
  const CameraModel cam = small_camera();
  std::vector<Eigen::Vector3f> v = {{-0.01f, -0.01f, 0.1f},  {0.01f, -0.01f, 0.1f},  {0.0f, 0.01f, 0.1f},
                                    {-0.01f, -0.01f, 0.05f}, {0.01f, -0.01f, 0.05f}, {0.0f, 0.01f, 0.05f}};
  std::vector<Eigen::Vector3i> t = {{0, 1, 2}, {3, 4, 5}};
  RasterBuffers rb;
  rasterize(cam, v, t, rb);
  EXPECT_EQ(rb.tri.at<int>(60, 80), 1);
  EXPECT_NEAR(rb.depth.at<float>(60, 80), 0.05f, 1e-7);
  EXPECT_EQ(rb.depth.at<float>(2, 2), 0.f);
  EXPECT_EQ(rb.tri.at<int>(2, 2), -1);
  // The far triangle's footprint is a subset of the near one's: no far pixel shows.
  EXPECT_EQ(cv::countNonZero(rb.tri == 0), 0);
  // Coverage: the pixel centre test, the near triangle spans x in [80-3, 80+3] at row cy+3.
  EXPECT_GT(cv::countNonZero(rb.tri == 1), 50);
}

}  // namespace
}  // namespace mspipe::synthetic
