#include <gtest/gtest.h>

#include <random>

#include "geometry_scene.hpp"
#include "place_recognition/sim3_refinement.hpp"

namespace mspipe::slam {
namespace {

using testing::make_pose;
using testing::rotation_error_deg;
using testing::test_K;

struct Problem {
  Sim3 S_1_2;
  std::vector<Sim3Match> matches;
  std::vector<bool> outlier;
};

// Points in front of camera 2, seen by camera 1 through a known similarity,
// pixels with 0.5 px noise; every `outlier_every`-th match is moved 30 px in image 1.
Problem make_problem(double scale, int n, int outlier_every, std::uint64_t seed) {
  std::mt19937 rng(static_cast<std::mt19937::result_type>(seed));
  std::uniform_real_distribution<double> x(-0.4, 0.4), z(0.8, 2.0);
  std::normal_distribution<double> noise(0.0, 0.5);
  Problem p;
  const Eigen::Isometry3d T = make_pose(Eigen::Vector3d(0.2, 1, 0.1), 12.0, Eigen::Vector3d(0.15, -0.05, 0.1));
  p.S_1_2 = {scale, T.linear(), T.translation()};
  const Eigen::Matrix3d K = test_K();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d X2(x(rng), x(rng), z(rng));
    const Eigen::Vector3d X1 = p.S_1_2 * X2;
    Sim3Match m;
    m.X1 = X1;
    m.X2 = X2;
    m.pixel1 = (K * X1).hnormalized() + Eigen::Vector2d(noise(rng), noise(rng));
    m.pixel2 = (K * X2).hnormalized() + Eigen::Vector2d(noise(rng), noise(rng));
    const bool bad = outlier_every > 0 && i % outlier_every == 0;
    if (bad) m.pixel1 += Eigen::Vector2d(30, -20);
    p.matches.push_back(m);
    p.outlier.push_back(bad);
  }
  return p;
}

Sim3 perturbed(const Sim3& S, double scale_factor) {
  const Eigen::Isometry3d d = make_pose(Eigen::Vector3d(1, 0.3, -0.2), 2.0, Eigen::Vector3d(0.02, 0.01, -0.015));
  return {S.s * scale_factor, d.linear() * S.R, S.t + d.translation()};
}

TEST(Sim3Refinement, RecoversTheSimilarityAndFlagsOutliers) {
  const Problem p = make_problem(1.7, 120, 6, 1);
  const Sim3RefinementResult r = refine_sim3(perturbed(p.S_1_2, 1.05), p.matches, test_K());
  ASSERT_TRUE(r.success);
  EXPECT_NEAR(r.S_1_2.s, 1.7, 1.7 * 0.005);
  EXPECT_LT(rotation_error_deg(r.S_1_2.R, p.S_1_2.R), 0.1);
  EXPECT_LT((r.S_1_2.t - p.S_1_2.t).norm(), 0.005);
  int correct = 0;
  for (std::size_t i = 0; i < p.matches.size(); ++i) correct += r.inliers[i] == !p.outlier[i];
  EXPECT_EQ(correct, static_cast<int>(p.matches.size()));
  EXPECT_EQ(r.num_inliers, 100);
}

// A place revisited from nearly the same viewpoint: 3 mm between the cameras
// at 6-9 cm depth. The reprojections alone fix the scale only through that
// baseline (1 px of noise would make it ~30 % wrong); from the points it is
// recovered to a fraction of a percent, from a start 5 % off.
TEST(Sim3Refinement, ScaleHoldsAtASmallBaseline) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> x(-0.03, 0.03), z(0.06, 0.09);
  std::normal_distribution<double> noise(0.0, 0.7);
  const Eigen::Isometry3d T = make_pose(Eigen::Vector3d(0, 0, 1), 4.0, Eigen::Vector3d(0.002, -0.002, 0.001));
  const Sim3 truth{1.07, T.linear(), T.translation()};
  std::vector<Sim3Match> matches;
  for (int i = 0; i < 150; ++i) {
    Sim3Match m;
    m.X2 = Eigen::Vector3d(x(rng), x(rng), z(rng));
    m.X1 = truth * m.X2;
    m.pixel1 = (test_K() * m.X1).hnormalized() + Eigen::Vector2d(noise(rng), noise(rng));
    m.pixel2 = (test_K() * m.X2).hnormalized() + Eigen::Vector2d(noise(rng), noise(rng));
    matches.push_back(m);
  }
  Sim3 start = truth;
  start.s *= 1.05;
  const Sim3RefinementResult r = refine_sim3(start, matches, test_K());
  ASSERT_TRUE(r.success);
  EXPECT_NEAR(r.S_1_2.s, 1.07, 1.07 * 0.005);
  EXPECT_LT(rotation_error_deg(r.S_1_2.R, truth.R), 0.1);
  EXPECT_GE(r.num_inliers, 145);
}

TEST(Sim3Refinement, FixedScaleKeepsTheScale) {
  const Problem p = make_problem(1.0, 80, 0, 2);
  Sim3RefinementOptions o;
  o.fix_scale = true;
  const Sim3RefinementResult r = refine_sim3(perturbed(p.S_1_2, 1.0), p.matches, test_K(), o);
  ASSERT_TRUE(r.success);
  EXPECT_EQ(r.S_1_2.s, 1.0);
  EXPECT_LT(rotation_error_deg(r.S_1_2.R, p.S_1_2.R), 0.1);
  EXPECT_LT((r.S_1_2.t - p.S_1_2.t).norm(), 0.005);
  EXPECT_EQ(r.num_inliers, 80);
}

TEST(Sim3Refinement, FailsWithTooFewInliersAndRejectsBadInput) {
  const Problem p = make_problem(1.2, 8, 0, 3);
  EXPECT_FALSE(refine_sim3(p.S_1_2, p.matches, test_K()).success);  // 8 < min_inliers 10
  Problem q = make_problem(1.2, 20, 0, 4);
  q.matches[3].inv_sigma2_2 = 0;
  EXPECT_THROW(refine_sim3(q.S_1_2, q.matches, test_K()), std::invalid_argument);
  Sim3RefinementOptions o;
  o.chi2 = -1;
  EXPECT_NE(o.validate().find("chi2 = -1 must be > 0"), std::string::npos);
  EXPECT_THROW(refine_sim3(p.S_1_2, p.matches, test_K(), o), std::invalid_argument);
}

}  // namespace
}  // namespace mspipe::slam
