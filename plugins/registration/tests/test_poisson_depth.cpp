// Poisson smoothing of a noisy model and depth frames as clouds, against the
// known surfaces they come from.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "depth_cloud.hpp"
#include "poisson_smoothing.hpp"
#include "synthetic_surface.hpp"

namespace mspipe::registration {
namespace {

double rms_height_error(const TriangleMesh& m, const testing::HeightField& f) {
  double sum = 0;
  for (const auto& v : m.vertices) sum += std::pow(v.z() - f.z(v.x(), v.y()), 2);
  return std::sqrt(sum / static_cast<double>(m.vertices.size()));
}

TEST(Poisson, SmoothsSegmentationNoiseAndKeepsLabels) {
  const testing::HeightField field(3, 30.0);
  TriangleMesh noisy = field.mesh(1.0);
  std::mt19937 rng(1);
  std::normal_distribution<float> g(0, 0.4f);
  for (auto& v : noisy.vertices) v.z() += g(rng);  // staircase-like segmentation noise
  compute_vertex_normals(noisy);
  PoissonOptions o;
  o.depth = 7;
  const TriangleMesh smooth = poisson_smooth(noisy, o);
  ASSERT_TRUE(smooth.consistent());
  EXPECT_GT(smooth.vertices.size(), noisy.vertices.size() / 4);
  EXPECT_EQ(smooth.labels.size(), smooth.vertices.size());
  EXPECT_EQ(smooth.normals.size(), smooth.vertices.size());
  const double before = rms_height_error(noisy, field), after = rms_height_error(smooth, field);
  EXPECT_NEAR(before, 0.4, 0.02);
  EXPECT_LT(after, 0.5 * before) << "Poisson should remove most of the noise";
  // Trimmed to the model: no vertex of the closing hull far above or below it.
  for (const auto& v : smooth.vertices) ASSERT_LT(std::abs(v.z() - field.z(v.x(), v.y())), 2.5);
  // Labels follow the nearest input vertex (x < 0: 1), orientation kept (normals up, as the input's).
  int wrong_label = 0, up = 0;
  for (std::size_t i = 0; i < smooth.vertices.size(); ++i) {
    const float x = smooth.vertices[i].x();
    if (std::abs(x) > 1.5f && smooth.labels[i] != (x < 0 ? 1 : 2)) ++wrong_label;
    if (smooth.normals[i].z() > 0) ++up;
  }
  EXPECT_EQ(wrong_label, 0);
  EXPECT_GT(up, static_cast<int>(0.95 * smooth.vertices.size()));
}

TEST(Poisson, RejectsUnusableInput) {
  TriangleMesh m;
  m.vertices.assign(5, Eigen::Vector3f::Zero());
  EXPECT_THROW(poisson_smooth(m, {}), std::invalid_argument);
  PoissonOptions o;
  o.depth = 1;
  EXPECT_NE(o.validate().find("depth = 1"), std::string::npos);
}

Frame plane_frame(float depth_m) {
  Frame f;
  f.index = 3;
  f.camera.width = 64;
  f.camera.height = 48;
  f.camera.fx = f.camera.fy = 50;
  f.camera.cx = 32;
  f.camera.cy = 24;
  f.depth = cv::Mat(48, 64, CV_32FC1, cv::Scalar(depth_m));
  f.labels = cv::Mat(48, 64, CV_8UC1, cv::Scalar(4));
  f.mask = cv::Mat::zeros(48, 64, CV_8UC1);
  f.mask(cv::Rect(0, 0, 16, 48)).setTo(255);  // an instrument over the left quarter
  f.depth.at<float>(10, 40) = 0;              // no depth there
  f.image = cv::Mat(48, 64, CV_8UC3, cv::Scalar(10, 20, 30));
  return f;
}

TEST(DepthCloud, BackProjectsValidUnmaskedPixels) {
  const Frame f = plane_frame(0.08f);
  DepthCloudOptions o;
  const PointCloud c = depth_to_cloud(f, o);
  EXPECT_EQ(c.unit, "mm");
  EXPECT_EQ(c.points->size(), 48u * 48u - 1u);  // left quarter masked, one pixel without depth
  ASSERT_EQ(c.labels.size(), c.points->size());
  EXPECT_EQ(c.labels.front(), 4);
  const auto& p = c.points->front();  // pixel (16, 0)
  EXPECT_NEAR(p.z, 80.0f, 1e-4);
  EXPECT_NEAR(p.x, (16 - 32) / 50.0 * 80.0, 1e-4);
  EXPECT_NEAR(p.y, (0 - 24) / 50.0 * 80.0, 1e-4);
  EXPECT_EQ(p.r, 30);
  EXPECT_EQ(p.b, 10);
  o.use_mask = false;
  o.stride = 2;
  EXPECT_EQ(depth_to_cloud(f, o).points->size(), 32u * 24u - 1u);  // (40, 10) is sampled and has no depth
  o.max_depth_m = 0.05;
  EXPECT_TRUE(depth_to_cloud(f, o).points->empty());
}

TEST(DepthCloud, NoiseHasTheRequestedSpreadAndIsSeeded) {
  const Frame f = plane_frame(0.1f);
  DepthCloudOptions o;
  o.noise_std_m = 0.001;
  const PointCloud a = depth_to_cloud(f, o), b = depth_to_cloud(f, o);
  double sum = 0;
  for (std::size_t i = 0; i < a.points->size(); ++i) {
    sum += std::pow((*a.points)[i].z - 100.0, 2);
    ASSERT_EQ((*a.points)[i].x, (*b.points)[i].x);
  }
  EXPECT_NEAR(std::sqrt(sum / static_cast<double>(a.points->size())), 1.0, 0.05);  // mm
  o.seed = 2;
  EXPECT_NE(depth_to_cloud(f, o).points->front().x, a.points->front().x);
}

TEST(DepthCloud, RefusesFramesItCannotUse) {
  Frame f = plane_frame(0.1f);
  f.camera.distortion_model = CameraModel::Distortion::kRadialTangential;
  f.camera.distortion = {0.1, 0, 0, 0};
  EXPECT_THROW(depth_to_cloud(f, {}), std::invalid_argument);
  Frame g;
  EXPECT_THROW(depth_to_cloud(g, {}), std::invalid_argument);
  DepthCloudOptions o;
  o.stride = 0;
  EXPECT_NE(o.validate().find("stride = 0"), std::string::npos);
}

}  // namespace
}  // namespace mspipe::registration
