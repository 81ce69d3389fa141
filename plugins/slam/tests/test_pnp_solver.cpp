// PnP RANSAC recovering a known pose from 2D-3D matches with 30 % outliers.
#include <gtest/gtest.h>

#include <random>

#include "geometry/pnp_solver.hpp"
#include "geometry_scene.hpp"

namespace mspipe::slam {
namespace {

using testing::make_pose;
using testing::project;
using testing::rotation_error_deg;
using testing::test_K;

struct Correspondences {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
  std::vector<double> sigma2;
  std::vector<bool> outlier;
};

Correspondences make_correspondences(std::mt19937& rng, const Eigen::Isometry3d& T_c_w, int n, double outliers) {
  std::uniform_real_distribution<double> u(0, 1);
  std::uniform_int_distribution<int> level(0, 3);
  std::normal_distribution<double> g(0, 1);
  Correspondences c;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d X = testing::random_visible_point(rng, T_c_w, 1.5, 6.0);
    const double s2 = std::pow(1.44, level(rng));  // pyramid level sigma^2
    Eigen::Vector2d x = project(test_K(), T_c_w, X) + 0.5 * std::sqrt(s2) * Eigen::Vector2d(g(rng), g(rng));
    const bool bad = u(rng) < outliers;
    if (bad) x += Eigen::Vector2d(15 + 60 * u(rng), 0).norm() * Eigen::Vector2d(g(rng), g(rng)).normalized();
    c.points.push_back(X);
    c.pixels.push_back(x);
    c.sigma2.push_back(s2);
    c.outlier.push_back(bad);
  }
  return c;
}

TEST(PnpSolver, RecoversAKnownPoseWith30PercentOutliers) {
  std::mt19937 rng(21);
  const Eigen::Isometry3d T = make_pose({0.3, -1, 0.2}, 25.0, {0.4, -0.2, 1.1});
  const Correspondences c = make_correspondences(rng, T, 300, 0.3);
  PnpOptions options;
  options.seed = 5;
  const PnpResult r = solve_pnp_ransac(c.points, c.pixels, test_K(), c.sigma2, options);
  ASSERT_TRUE(r.success);
  EXPECT_LT(rotation_error_deg(r.T_camera_world.rotation(), T.rotation()), 0.1);
  EXPECT_LT((r.T_camera_world.inverse().translation() - T.inverse().translation()).norm(), 0.01);
  int outliers_accepted = 0, inliers_rejected = 0, num_outliers = 0;
  for (std::size_t i = 0; i < c.outlier.size(); ++i) {
    num_outliers += c.outlier[i];
    outliers_accepted += c.outlier[i] && r.inliers[i];
    inliers_rejected += !c.outlier[i] && !r.inliers[i];
  }
  EXPECT_GT(num_outliers, 70);
  EXPECT_EQ(outliers_accepted, 0);
  EXPECT_LE(inliers_rejected, 10);  // 5 % of Gaussian errors exceed the 95 % bound... of ~210
  EXPECT_EQ(r.num_inliers, static_cast<int>(std::count(r.inliers.begin(), r.inliers.end(), true)));
}

TEST(PnpSolver, DeterministicForASeedAndFailsOnGarbage) {
  std::mt19937 rng(22);
  const Eigen::Isometry3d T = make_pose({1, 0, 0}, 10.0, {0, 0.1, 0.3});
  const Correspondences c = make_correspondences(rng, T, 100, 0.3);
  PnpOptions options;
  options.seed = 9;
  const PnpResult a = solve_pnp_ransac(c.points, c.pixels, test_K(), c.sigma2, options);
  const PnpResult b = solve_pnp_ransac(c.points, c.pixels, test_K(), c.sigma2, options);
  ASSERT_TRUE(a.success);
  EXPECT_TRUE(a.T_camera_world.matrix() == b.T_camera_world.matrix());
  EXPECT_EQ(a.inliers, b.inliers);

  // Pixels unrelated to the points: no pose explains 15 of them.
  Correspondences garbage = c;
  std::uniform_real_distribution<double> u(0, 1);
  for (auto& x : garbage.pixels) x = Eigen::Vector2d(640 * u(rng), 480 * u(rng));
  EXPECT_FALSE(solve_pnp_ransac(garbage.points, garbage.pixels, test_K(), {}, options).success);
  // Too few correspondences.
  const std::vector<Eigen::Vector3d> four(c.points.begin(), c.points.begin() + 4);
  const std::vector<Eigen::Vector2d> four_px(c.pixels.begin(), c.pixels.begin() + 4);
  EXPECT_FALSE(solve_pnp_ransac(four, four_px, test_K(), {}, options).success);
}

TEST(PnpSolver, RejectsBadInput) {
  const std::vector<Eigen::Vector3d> points(10, Eigen::Vector3d(0, 0, 1));
  const std::vector<Eigen::Vector2d> pixels(9, Eigen::Vector2d(1, 1));
  EXPECT_THROW(solve_pnp_ransac(points, pixels, test_K(), {}, PnpOptions{}), std::invalid_argument);
  const std::vector<Eigen::Vector2d> ten(10, Eigen::Vector2d(1, 1));
  EXPECT_THROW(solve_pnp_ransac(points, ten, test_K(), std::vector<double>(10, -1.0), PnpOptions{}),
               std::invalid_argument);
  PnpOptions bad;
  bad.confidence = 1.0;
  try {
    solve_pnp_ransac(points, ten, test_K(), {}, bad);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("confidence"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mspipe::slam
