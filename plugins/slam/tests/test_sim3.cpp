// Sim(3) closed form and RANSAC: known scale, rotation and translation with
// outliers, and fix_scale (SE(3)).
#include <gtest/gtest.h>

#include <random>

#include "geometry/sim3.hpp"
#include "geometry_scene.hpp"

namespace mspipe::slam {
namespace {

using testing::make_pose;
using testing::rotation_error_deg;
using testing::test_K;

Sim3 make_sim3(double s, const Eigen::Vector3d& axis, double angle_deg, const Eigen::Vector3d& t) {
  return {s, make_pose(axis, angle_deg, t).rotation(), t};
}

TEST(Sim3, AlgebraIsConsistent) {
  const Sim3 a = make_sim3(2.0, {0, 1, 0}, 30, {1, 2, 3}), b = make_sim3(0.5, {1, 0, 1}, -20, {0, -1, 0.5});
  const Eigen::Vector3d p(0.3, -0.7, 2.0);
  EXPECT_LT(((a * b) * p - a * (b * p)).norm(), 1e-12);
  EXPECT_LT((a.inverse() * (a * p) - p).norm(), 1e-12);
  // to_isometry: the rigid camera pose of a similarity S_c_w = [sR | t] is [R | t / s].
  const Eigen::Isometry3d T = a.to_isometry();
  EXPECT_LT((T * p - (a * p) / a.s).norm(), 1e-12);
}

TEST(Sim3, ClosedFormIsExactOnNoiseFreePoints) {
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(-2, 2);
  const Sim3 S = make_sim3(1.7, {0.2, 1, -0.3}, 40.0, {0.5, -1.0, 2.0});
  std::vector<Eigen::Vector3d> p1, p2;
  for (int i = 0; i < 20; ++i) {
    p2.emplace_back(u(rng), u(rng), u(rng));
    p1.push_back(S * p2.back());
  }
  const Sim3 E = estimate_sim3(p1, p2, false);
  EXPECT_NEAR(E.s, 1.7, 1e-9);
  EXPECT_LT(rotation_error_deg(E.R, S.R), 1e-7);
  EXPECT_LT((E.t - S.t).norm(), 1e-9);
  EXPECT_THROW(estimate_sim3(std::vector<Eigen::Vector3d>(2), std::vector<Eigen::Vector3d>(2), false),
               std::invalid_argument);
  EXPECT_THROW(estimate_sim3(p1, std::vector<Eigen::Vector3d>(3), false), std::invalid_argument);
}

/// Matches between two keyframes related by S_1_2: points in each camera
/// frame with depth noise, observed pixels with 0.5 px noise; `outliers` of
/// them are points of camera 2 unrelated to camera 1's.
struct Matches {
  std::vector<Eigen::Vector3d> c1, c2;
  std::vector<Eigen::Vector2d> px1, px2;
  std::vector<double> s2_1, s2_2;
  std::vector<bool> outlier;
};

Matches make_matches(std::mt19937& rng, const Sim3& S_1_2, int n, double outliers) {
  const Eigen::Matrix3d K = test_K();
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  const Sim3 S_2_1 = S_1_2.inverse();
  Matches m;
  while (static_cast<int>(m.c1.size()) < n) {
    const Eigen::Vector3d X1 = testing::random_visible_point(rng, Eigen::Isometry3d::Identity(), 2.0, 6.0);
    Eigen::Vector3d X2 = S_2_1 * X1;
    if (X2.z() <= 0.5 || !testing::in_image((K * X2).hnormalized())) continue;
    const bool bad = u(rng) < outliers;
    if (bad) X2 = testing::random_visible_point(rng, Eigen::Isometry3d::Identity(), 2.0 / S_1_2.s, 6.0 / S_1_2.s);
    m.px1.push_back((K * X1).hnormalized() + 0.5 * Eigen::Vector2d(g(rng), g(rng)));
    m.px2.push_back((K * X2).hnormalized() + 0.5 * Eigen::Vector2d(g(rng), g(rng)));
    // Triangulated points carry depth noise of about 1 %.
    m.c1.push_back(X1 * (1 + 0.01 * g(rng)));
    m.c2.push_back(X2 * (1 + 0.01 * g(rng)));
    m.s2_1.push_back(1.0);
    m.s2_2.push_back(1.44);
    m.outlier.push_back(bad);
  }
  return m;
}

TEST(Sim3, RansacRecoversScaleRotationTranslationWithOutliers) {
  std::mt19937 rng(32);
  const Sim3 S = make_sim3(2.5, {0.1, 1, 0.2}, 12.0, {0.3, -0.1, 0.4});
  const Matches m = make_matches(rng, S, 200, 0.3);
  Sim3RansacOptions options;
  options.seed = 2;
  const Sim3Result r = estimate_sim3_ransac(m.c1, m.c2, m.px1, m.px2, m.s2_1, m.s2_2, test_K(), options);
  ASSERT_TRUE(r.success);
  EXPECT_NEAR(r.S_1_2.s, 2.5, 2.5 * 0.01);
  EXPECT_LT(rotation_error_deg(r.S_1_2.R, S.R), 0.3);
  EXPECT_LT((r.S_1_2.t - S.t).norm(), 0.05);
  int accepted_outliers = 0, rejected_inliers = 0, num_outliers = 0;
  for (std::size_t i = 0; i < m.outlier.size(); ++i) {
    num_outliers += m.outlier[i];
    accepted_outliers += m.outlier[i] && r.inliers[i];
    rejected_inliers += !m.outlier[i] && !r.inliers[i];
  }
  EXPECT_GT(num_outliers, 40);
  EXPECT_LE(accepted_outliers, 2);  // an unrelated point may by chance project near both pixels
  EXPECT_LE(rejected_inliers, 20);  // of ~140: 1 % depth noise moves some off by a few pixels
  const Sim3Result again = estimate_sim3_ransac(m.c1, m.c2, m.px1, m.px2, m.s2_1, m.s2_2, test_K(), options);
  EXPECT_EQ(again.inliers, r.inliers);
  EXPECT_EQ(again.S_1_2.s, r.S_1_2.s);
}

TEST(Sim3, FixScaleEstimatesARigidTransform) {
  std::mt19937 rng(33);
  const Sim3 S = make_sim3(1.0, {1, 0.2, 0}, -9.0, {-0.2, 0.1, 0.3});
  const Matches m = make_matches(rng, S, 150, 0.25);
  Sim3RansacOptions options;
  options.fix_scale = true;
  const Sim3Result r = estimate_sim3_ransac(m.c1, m.c2, m.px1, m.px2, {}, {}, test_K(), options);
  ASSERT_TRUE(r.success);
  EXPECT_EQ(r.S_1_2.s, 1.0);
  EXPECT_LT(rotation_error_deg(r.S_1_2.R, S.R), 0.3);
  EXPECT_LT((r.S_1_2.t - S.t).norm(), 0.03);

  // With a real scale change of 2, a rigid fit cannot explain the matches.
  const Matches scaled = make_matches(rng, make_sim3(2.0, {1, 0.2, 0}, -9.0, {-0.2, 0.1, 0.3}), 150, 0.0);
  const Sim3Result rigid =
      estimate_sim3_ransac(scaled.c1, scaled.c2, scaled.px1, scaled.px2, {}, {}, test_K(), options);
  options.fix_scale = false;
  const Sim3Result similar =
      estimate_sim3_ransac(scaled.c1, scaled.c2, scaled.px1, scaled.px2, {}, {}, test_K(), options);
  ASSERT_TRUE(similar.success);
  EXPECT_NEAR(similar.S_1_2.s, 2.0, 0.02);
  EXPECT_LT(rigid.num_inliers, similar.num_inliers / 2);
}

TEST(Sim3, RejectsBadInput) {
  const std::vector<Eigen::Vector3d> p(30, Eigen::Vector3d(0, 0, 1));
  const std::vector<Eigen::Vector2d> px(30, Eigen::Vector2d(320, 240)), short_px(29);
  EXPECT_THROW(estimate_sim3_ransac(p, p, px, short_px, {}, {}, test_K(), Sim3RansacOptions{}), std::invalid_argument);
  Sim3RansacOptions bad;
  bad.min_inliers = 2;
  EXPECT_THROW(estimate_sim3_ransac(p, p, px, px, {}, {}, test_K(), bad), std::invalid_argument);
  const Sim3Result few = estimate_sim3_ransac(
      std::vector<Eigen::Vector3d>(p.begin(), p.begin() + 10), std::vector<Eigen::Vector3d>(p.begin(), p.begin() + 10),
      std::vector<Eigen::Vector2d>(px.begin(), px.begin() + 10),
      std::vector<Eigen::Vector2d>(px.begin(), px.begin() + 10), {}, {}, test_K(), Sim3RansacOptions{});
  EXPECT_FALSE(few.success);
}

}  // namespace
}  // namespace mspipe::slam
