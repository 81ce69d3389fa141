// Linear triangulation against known points, and each acceptance check
// (depth, parallax, reprojection, scale consistency) rejecting what it must.
#include <gtest/gtest.h>

#include <random>

#include "geometry/triangulation.hpp"
#include "geometry_scene.hpp"

namespace mspipe::slam {
namespace {

using testing::make_pose;
using testing::project;
using testing::test_K;

struct Pair {
  Eigen::Isometry3d T1 = make_pose({0.1, 1, 0}, 10.0, {0.3, -0.2, 0.1});
  Eigen::Isometry3d T2 = make_pose({0, 1, 0.2}, 14.0, {-0.2, -0.2, 0.15});
};

TEST(Triangulation, RecoversKnownPointsExactlyAndWithNoise) {
  const Pair pair;
  const Eigen::Matrix3d K = test_K();
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0, 0.5);
  double worst_exact = 0;
  std::vector<double> noisy_errors;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d X = testing::random_visible_point(rng, pair.T1, 2.0, 6.0);
    if ((pair.T2 * X).z() <= 0) continue;
    const Eigen::Vector2d x1 = project(K, pair.T1, X), x2 = project(K, pair.T2, X);
    Eigen::Vector3d Y;
    ASSERT_TRUE(triangulate_dlt(K, pair.T1, pair.T2, x1, x2, &Y));
    worst_exact = std::max(worst_exact, (Y - X).norm());
    const Eigen::Vector2d n1(noise(rng), noise(rng)), n2(noise(rng), noise(rng));
    ASSERT_TRUE(triangulate_dlt(K, pair.T1, pair.T2, x1 + n1, x2 + n2, &Y));
    noisy_errors.push_back((Y - X).norm() / (X - pair.T1.inverse().translation()).norm());
  }
  EXPECT_LT(worst_exact, 1e-9);
  std::sort(noisy_errors.begin(), noisy_errors.end());
  EXPECT_LT(noisy_errors[noisy_errors.size() / 2], 0.01);  // relative depth error with 0.5 px noise
}

TEST(Triangulation, ParallelRaysHaveNoSolution) {
  const Eigen::Isometry3d T1 = Eigen::Isometry3d::Identity();
  const Eigen::Isometry3d T2 = make_pose({0, 1, 0}, 0.0, {-0.5, 0, 0});
  Eigen::Vector3d Y;
  // Same pixel in two translated cameras with equal orientation: rays parallel.
  EXPECT_FALSE(triangulate_dlt(test_K(), T1, T2, {320, 240}, {320, 240}, &Y));
}

TEST(Triangulation, ParallaxCosineOfKnownGeometry) {
  // Centres at x = -1 and x = +1, point at (0, 0, 1): rays at right angles.
  Eigen::Isometry3d T1 = Eigen::Isometry3d::Identity(), T2 = Eigen::Isometry3d::Identity();
  T1.translation() = Eigen::Vector3d(1, 0, 0);   // centre (-1, 0, 0)
  T2.translation() = Eigen::Vector3d(-1, 0, 0);  // centre (1, 0, 0)
  EXPECT_NEAR(parallax_cosine(T1, T2, {0, 0, 1}), 0.0, 1e-12);
  EXPECT_NEAR(parallax_cosine(T1, T2, {0, 0, 1e6}), 1.0, 1e-9);
}

TEST(Triangulation, AcceptsAGoodPoint) {
  const Pair pair;
  const Eigen::Matrix3d K = test_K();
  const Eigen::Vector3d X = pair.T1.inverse() * Eigen::Vector3d(0.2, 0.1, 3.0);
  EXPECT_TRUE(accept_triangulated(K, pair.T1, pair.T2, project(K, pair.T1, X), project(K, pair.T2, X), X, 1, 1));
}

TEST(Triangulation, RejectsAPointBehindACamera) {
  const Pair pair;
  const Eigen::Matrix3d K = test_K();
  // Behind camera 1: its pixel is where the mirrored ray would land.
  const Eigen::Vector3d X = pair.T1.inverse() * Eigen::Vector3d(0.2, 0.1, -3.0);
  const Eigen::Vector2d x1 = (K * (pair.T1 * X)).hnormalized();
  const Eigen::Vector2d x2 = (K * (pair.T2 * X)).hnormalized();
  EXPECT_FALSE(accept_triangulated(K, pair.T1, pair.T2, x1, x2, X, 1, 1));
  // Behind camera 2 only.
  const Eigen::Isometry3d T2_flipped = make_pose({0, 1, 0}, 180.0, {0, 0, 0}) * pair.T1;
  const Eigen::Vector3d Y = pair.T1.inverse() * Eigen::Vector3d(0.2, 0.1, 3.0);
  EXPECT_LT((T2_flipped * Y).z(), 0);
  EXPECT_FALSE(accept_triangulated(K, pair.T1, T2_flipped, project(K, pair.T1, Y), (K * (T2_flipped * Y)).hnormalized(),
                                   Y, 1, 1));
}

TEST(Triangulation, RejectsLowParallax) {
  const Eigen::Matrix3d K = test_K();
  const Eigen::Isometry3d T1 = Eigen::Isometry3d::Identity();
  const Eigen::Isometry3d T2 = make_pose({0, 1, 0}, 0.0, {-0.05, 0, 0});  // 5 cm baseline
  const Eigen::Vector3d far(0.1, 0, 10.0);                                // about 0.29 degrees
  EXPECT_FALSE(accept_triangulated(K, T1, T2, project(K, T1, far), project(K, T2, far), far, 1, 1));
  const Eigen::Vector3d near(0.1, 0, 1.0);  // about 2.9 degrees
  EXPECT_TRUE(accept_triangulated(K, T1, T2, project(K, T1, near), project(K, T2, near), near, 1, 1));
}

TEST(Triangulation, RejectsReprojectionErrorBeyondTheLevelBound) {
  const Pair pair;
  const Eigen::Matrix3d K = test_K();
  const Eigen::Vector3d X = pair.T1.inverse() * Eigen::Vector3d(0.2, 0.1, 3.0);
  const Eigen::Vector2d x1 = project(K, pair.T1, X) + Eigen::Vector2d(3.0, 0.0);  // 9 px^2 > 5.991
  const Eigen::Vector2d x2 = project(K, pair.T2, X);
  EXPECT_FALSE(accept_triangulated(K, pair.T1, pair.T2, x1, x2, X, 1, 1));
  // At a coarser level (sigma^2 = 1.2^4) the same error is within the bound.
  const double s2 = std::pow(1.2, 4);
  TriangulationCheck no_scale_test;
  no_scale_test.scale_consistency_factor = 0;
  EXPECT_TRUE(accept_triangulated(K, pair.T1, pair.T2, x1, x2, X, s2, 1, no_scale_test));
}

TEST(Triangulation, RejectsInconsistentScale) {
  const Eigen::Matrix3d K = test_K();
  const Eigen::Isometry3d T1 = Eigen::Isometry3d::Identity();
  const Eigen::Isometry3d T2 = make_pose({0, 1, 0}, 0.0, {-0.5, 0, 0});
  const Eigen::Vector3d X(0.25, 0, 3.0);  // about equally far from both centres
  const Eigen::Vector2d x1 = project(K, T1, X), x2 = project(K, T2, X);
  const double level6 = std::pow(1.2, 12);  // sigma^2 of pyramid level 6: scale 2.99
  EXPECT_TRUE(accept_triangulated(K, T1, T2, x1, x2, X, 1, 1));
  EXPECT_FALSE(accept_triangulated(K, T1, T2, x1, x2, X, level6, 1));
  EXPECT_FALSE(accept_triangulated(K, T1, T2, x1, x2, X, 1, level6));
  TriangulationCheck off;
  off.scale_consistency_factor = 0;
  EXPECT_TRUE(accept_triangulated(K, T1, T2, x1, x2, X, level6, 1, off));
  // Three times closer to camera 1 than to camera 2: the patch looks three
  // times larger in view 1, so it is found three pyramid-scales coarser there.
  const Eigen::Isometry3d T2_behind = make_pose({0, 1, 0}, 0.0, {0, 0, 6.0});  // centre (0, 0, -6)
  const Eigen::Vector3d Y(0.5, 0, 3.0);                                        // 3.04 from camera 1, 9.01 from camera 2
  const Eigen::Vector2d y1 = project(K, T1, Y), y2 = project(K, T2_behind, Y);
  EXPECT_TRUE(accept_triangulated(K, T1, T2_behind, y1, y2, Y, 9.0, 1.0));
  EXPECT_FALSE(accept_triangulated(K, T1, T2_behind, y1, y2, Y, 1.0, 9.0));
  EXPECT_FALSE(accept_triangulated(K, T1, T2_behind, y1, y2, Y, 1.0, 1.0));
}

}  // namespace
}  // namespace mspipe::slam
