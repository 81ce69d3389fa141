// Two-view initialisation on seeded synthetic scenes: model selection (H on a
// plane, F on a general scene), motion and structure against ground truth
// with noise and outliers, and the refusals (low parallax, pure rotation, too
// few matches).
#include <gtest/gtest.h>

#include <random>

#include "geometry/two_view_initializer.hpp"
#include "geometry_scene.hpp"

namespace mspipe::slam {
namespace {

using testing::angle_deg;
using testing::make_pose;
using testing::make_two_view_scene;
using testing::rotation_error_deg;
using testing::test_K;

/// Median relative error of the triangulated points against the truth, the
/// reconstruction scaled by |t_true| (the result's translation has unit norm).
double median_structure_error(const TwoViewResult& r, const testing::TwoViewScene& s) {
  std::vector<double> errors;
  const double scale = s.T_2_1.translation().norm();
  for (std::size_t i = 0; i < s.X.size(); ++i)
    if (r.triangulated[i] && !s.outlier[i]) errors.push_back((r.points[i] * scale - s.X[i]).norm() / s.X[i].norm());
  if (errors.empty()) return 1e9;
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  return errors[errors.size() / 2];
}

int triangulated_outliers(const TwoViewResult& r, const testing::TwoViewScene& s) {
  int count = 0;
  for (std::size_t i = 0; i < s.X.size(); ++i) count += r.triangulated[i] && s.outlier[i];
  return count;
}

TEST(TwoViewInitializer, GeneralSceneChoosesFundamentalAndRecoversMotion) {
  std::mt19937 rng(11);
  const Eigen::Isometry3d T = make_pose({0.2, 1, 0.1}, 4.0, {-0.45, 0.05, 0.08});
  const auto scene = make_two_view_scene(rng, 500, false, T, 0.5, 0.2);
  TwoViewOptions options;
  options.seed = 3;
  const TwoViewResult r = initialize_two_view(scene.x1, scene.x2, test_K(), options);
  ASSERT_TRUE(r.success) << r.reason;
  EXPECT_EQ(r.model, TwoViewResult::Model::kFundamental);
  EXPECT_LT(r.ratio, 0.45);
  EXPECT_GT(r.score_f, r.score_h);
  EXPECT_LT(rotation_error_deg(r.T_2_1.rotation(), T.rotation()), 0.1);
  EXPECT_LT(angle_deg(r.T_2_1.translation(), T.translation()), 1.0);
  EXPECT_NEAR(r.T_2_1.translation().norm(), 1.0, 1e-9);
  EXPECT_GT(r.num_triangulated, 350);  // of ~400 inliers
  EXPECT_GT(r.parallax_deg, 2.0);
  EXPECT_LT(median_structure_error(r, scene), 0.02);
  EXPECT_LE(triangulated_outliers(r, scene), 5);
}

TEST(TwoViewInitializer, PlanarSceneChoosesHomographyAndRecoversMotion) {
  std::mt19937 rng(12);
  const Eigen::Isometry3d T = make_pose({-0.3, 1, 0.2}, 5.0, {-0.5, 0.1, 0.05});
  const auto scene = make_two_view_scene(rng, 500, true, T, 0.5, 0.2);
  TwoViewOptions options;
  options.seed = 4;
  const TwoViewResult r = initialize_two_view(scene.x1, scene.x2, test_K(), options);
  ASSERT_TRUE(r.success) << r.reason;
  EXPECT_EQ(r.model, TwoViewResult::Model::kHomography);
  EXPECT_GT(r.ratio, 0.45);
  EXPECT_LT(rotation_error_deg(r.T_2_1.rotation(), T.rotation()), 0.1);
  EXPECT_LT(angle_deg(r.T_2_1.translation(), T.translation()), 1.0);
  EXPECT_GT(r.num_triangulated, 350);
  EXPECT_LT(median_structure_error(r, scene), 0.02);
  EXPECT_LE(triangulated_outliers(r, scene), 5);
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST(TwoViewInitializer, TwentyRandomScenes) {
  // Not one lucky configuration: 10 general and 10 planar scenes with random
  // motions (lateral for the planar ones, as an endoscope sweeping tissue).
  // The two-view problem leaves the rotation about the axis perpendicular to
  // the translation weakly determined (its flow is mostly along the epipolar
  // lines, absorbed by the free depths): even the maximum-likelihood estimate
  // has ~0.05 degrees of error here, so the worst case gets a looser bound.
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(-1, 1);
  int general_ok = 0, planar_ok = 0;
  std::vector<double> rotation, direction;
  for (int trial = 0; trial < 20; ++trial) {
    const bool planar = trial % 2 == 0;
    const Eigen::Vector3d t(0.5 * u(rng), 0.3 * u(rng), (planar ? 0.05 : 0.2) * u(rng));
    const Eigen::Isometry3d T = make_pose({u(rng), u(rng), u(rng)}, 3.0 + 2.0 * u(rng), t.normalized() * 0.5);
    const auto scene = make_two_view_scene(rng, 600, planar, T, 0.5, 0.2);
    TwoViewOptions options;
    options.seed = static_cast<std::uint64_t>(trial);
    const TwoViewResult r = initialize_two_view(scene.x1, scene.x2, test_K(), options);
    if (!r.success) {
      // The only acceptable refusal: a planar scene's twofold ambiguity.
      EXPECT_TRUE(planar && r.reason.find("ambiguous") != std::string::npos) << "trial " << trial << ": " << r.reason;
      continue;
    }
    EXPECT_EQ(r.model, planar ? TwoViewResult::Model::kHomography : TwoViewResult::Model::kFundamental)
        << "trial " << trial << " ratio " << r.ratio;
    (planar ? planar_ok : general_ok) += 1;
    rotation.push_back(rotation_error_deg(r.T_2_1.rotation(), T.rotation()));
    direction.push_back(angle_deg(r.T_2_1.translation(), T.translation()));
  }
  EXPECT_EQ(general_ok, 10);
  EXPECT_GE(planar_ok, 7);
  EXPECT_LT(median(rotation), 0.06);
  EXPECT_LT(*std::max_element(rotation.begin(), rotation.end()), 0.2);
  EXPECT_LT(median(direction), 0.5);
  EXPECT_LT(*std::max_element(direction.begin(), direction.end()), 1.5);
}

TEST(TwoViewInitializer, RefusesThePlanarTwofoldAmbiguity) {
  // A plane seen with a mostly forward motion: both homography solutions put
  // every point in front of both cameras.
  std::mt19937 rng(18);
  const auto scene = make_two_view_scene(rng, 500, true, make_pose({0.3, 1, 0}, 3.0, {-0.2, 0.3, -0.4}), 0.5, 0.1);
  const TwoViewResult r = initialize_two_view(scene.x1, scene.x2, test_K(), TwoViewOptions{});
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.model, TwoViewResult::Model::kHomography);
  EXPECT_NE(r.reason.find("ambiguous"), std::string::npos) << r.reason;
}

TEST(TwoViewInitializer, DeterministicForASeed) {
  std::mt19937 rng(13);
  const auto scene = make_two_view_scene(rng, 300, false, make_pose({0, 1, 0}, 3.0, {-0.4, 0, 0.1}), 0.5, 0.2);
  TwoViewOptions options;
  options.seed = 17;
  const TwoViewResult a = initialize_two_view(scene.x1, scene.x2, test_K(), options);
  const TwoViewResult b = initialize_two_view(scene.x1, scene.x2, test_K(), options);
  ASSERT_TRUE(a.success) << a.reason;
  EXPECT_EQ(a.score_h, b.score_h);
  EXPECT_EQ(a.score_f, b.score_f);
  EXPECT_TRUE(a.T_2_1.matrix() == b.T_2_1.matrix());
  EXPECT_EQ(a.triangulated, b.triangulated);
  for (std::size_t i = 0; i < a.points.size(); ++i) EXPECT_TRUE(a.points[i] == b.points[i]);
}

TEST(TwoViewInitializer, RefusesLowParallaxWithAReason) {
  std::mt19937 rng(14);
  // 1 cm sideways at 3..8 m: about 0.1 degrees of parallax.
  const auto scene = make_two_view_scene(rng, 500, false, make_pose({0, 1, 0}, 2.0, {-0.01, 0, 0}), 0.5, 0.1);
  const TwoViewResult r = initialize_two_view(scene.x1, scene.x2, test_K(), TwoViewOptions{});
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.reason.find("parallax"), std::string::npos) << r.reason;
}

TEST(TwoViewInitializer, RefusesPureRotation) {
  std::mt19937 rng(15);
  const auto scene = make_two_view_scene(rng, 400, false, make_pose({0.3, 1, 0}, 6.0, {0, 0, 0}), 0.5, 0.1);
  const TwoViewResult r = initialize_two_view(scene.x1, scene.x2, test_K(), TwoViewOptions{});
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.model, TwoViewResult::Model::kHomography);  // a rotation is a homography of any scene
  EXPECT_NE(r.reason.find("parallax"), std::string::npos) << r.reason;
}

TEST(TwoViewInitializer, ParallaxThresholdIsHonoured) {
  std::mt19937 rng(16);
  const auto scene = make_two_view_scene(rng, 400, false, make_pose({0, 1, 0}, 2.0, {-0.3, 0, 0}), 0.5, 0.1);
  TwoViewOptions options;
  const TwoViewResult ok = initialize_two_view(scene.x1, scene.x2, test_K(), options);
  ASSERT_TRUE(ok.success) << ok.reason;
  options.min_parallax_deg = ok.parallax_deg + 0.5;
  const TwoViewResult refused = initialize_two_view(scene.x1, scene.x2, test_K(), options);
  EXPECT_FALSE(refused.success);
  EXPECT_NE(refused.reason.find("min_parallax_deg"), std::string::npos) << refused.reason;
}

// At the threshold the refined motion's parallax may fall below the
// unrefined one's: an accepted result has at least min_parallax_deg under the
// motion it returns, whichever it is (sideways motions of 0.9-1.2 degrees,
// outliers, noise).
TEST(TwoViewInitializer, AnAcceptedResultHasTheParallaxAskedFor) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(0, 1);
  int accepted = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const double lateral = 0.075 + 0.035 * u(rng);  // ~0.9-1.2 degrees at depth 3..8
    const Eigen::Isometry3d T =
        make_pose({u(rng) - 0.5, 1, u(rng) - 0.5}, 1.0 + u(rng), {-lateral, 0.2 * lateral * (u(rng) - 0.5), 0});
    const auto scene = make_two_view_scene(rng, 250, false, T, 0.8, 0.25);
    TwoViewOptions options;
    options.seed = static_cast<std::uint64_t>(trial);
    const TwoViewResult r = initialize_two_view(scene.x1, scene.x2, test_K(), options);
    if (!r.success) continue;
    ++accepted;
    EXPECT_GE(r.parallax_deg, options.min_parallax_deg) << "trial " << trial;
  }
  EXPECT_GT(accepted, 5);
}

TEST(TwoViewInitializer, TooFewMatchesAndBadInput) {
  const std::vector<cv::Point2f> few(5, cv::Point2f(1, 2));
  const TwoViewResult r = initialize_two_view(few, few, test_K(), TwoViewOptions{});
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.reason.find("at least 8"), std::string::npos) << r.reason;
  EXPECT_THROW(initialize_two_view(few, std::vector<cv::Point2f>(6), test_K(), TwoViewOptions{}),
               std::invalid_argument);
  TwoViewOptions bad;
  bad.homography_ratio = 1.5;
  try {
    initialize_two_view(few, few, test_K(), bad);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("homography_ratio = 1.5"), std::string::npos) << e.what();
  }
  std::vector<cv::Point2f> nan_points(10, cv::Point2f(1, 2));
  nan_points[3].x = std::nanf("");
  EXPECT_THROW(initialize_two_view(nan_points, nan_points, test_K(), TwoViewOptions{}), std::invalid_argument);
}

}  // namespace
}  // namespace mspipe::slam
