// Known-answer tests of the two-view initialisation beside an independently
// moving object (issue 23): a rigid "instrument" in a compact part of the view
// moves on its own while the camera moves relative to the tissue.
#include <gtest/gtest.h>

#include <random>

#include "geometry/multi_motion_initializer.hpp"
#include "geometry_scene.hpp"

namespace mspipe::slam {
namespace {

using testing::angle_deg;
using testing::make_pose;
using testing::rotation_error_deg;
using testing::test_K;

const cv::Size kImage(640, 480);

struct TwoMotionScene {
  std::vector<cv::Point2f> x1, x2;
  std::vector<bool> on_object;
  Eigen::Isometry3d T_2_1 = Eigen::Isometry3d::Identity();  ///< the camera's motion relative to the tissue
};

// `tissue` matches spread over the view at depth 3..8, `object` matches in the
// region `box` at depth 2..3 that move by `object_motion` (in camera 1's frame)
// between the views, and a few random outliers.
TwoMotionScene make_scene(std::mt19937& rng, int tissue, int object, const cv::Rect2d& box,
                          const Eigen::Isometry3d& T_2_1, const Eigen::Isometry3d& object_motion) {
  const Eigen::Matrix3d K = test_K();
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 0.5);
  TwoMotionScene s;
  s.T_2_1 = T_2_1;
  auto add = [&](bool on_object) {
    for (;;) {
      const Eigen::Vector2d px = on_object ? Eigen::Vector2d(box.x + u(rng) * box.width, box.y + u(rng) * box.height)
                                           : Eigen::Vector2d(u(rng) * kImage.width, u(rng) * kImage.height);
      if (!on_object && box.contains(cv::Point2d(px.x(), px.y()))) continue;  // the object hides the tissue there
      const Eigen::Vector3d X = (K.inverse() * px.homogeneous()) * (on_object ? 2.0 + u(rng) : 3.0 + 5.0 * u(rng));
      const Eigen::Vector3d X2 = T_2_1 * (on_object ? object_motion * X : X);
      if (X2.z() <= 0.1) continue;
      const Eigen::Vector3d p2 = K * X2 / X2.z();
      if (p2.x() < 0 || p2.y() < 0 || p2.x() >= kImage.width || p2.y() >= kImage.height) continue;
      s.x1.emplace_back(static_cast<float>(px.x() + noise(rng)), static_cast<float>(px.y() + noise(rng)));
      s.x2.emplace_back(static_cast<float>(p2.x() + noise(rng)), static_cast<float>(p2.y() + noise(rng)));
      s.on_object.push_back(on_object);
      return;
    }
  };
  for (int i = 0; i < tissue; ++i) add(false);
  for (int i = 0; i < object; ++i) add(true);
  for (int i = 0; i < (tissue + object) / 20; ++i) {  // 5 % wrong matches
    s.x1.emplace_back(static_cast<float>(u(rng) * kImage.width), static_cast<float>(u(rng) * kImage.height));
    s.x2.emplace_back(static_cast<float>(u(rng) * kImage.width), static_cast<float>(u(rng) * kImage.height));
    s.on_object.push_back(false);
  }
  return s;
}

int triangulated_on_object(const TwoViewResult& r, const TwoMotionScene& s) {
  int n = 0;
  for (std::size_t i = 0; i < s.on_object.size(); ++i) n += r.triangulated[i] && s.on_object[i];
  return n;
}

// The camera pivots a little; the instrument, 40 % of the view and more
// textured than the tissue (60 % of the matches), swings across it.
const Eigen::Isometry3d kCamera = make_pose({0.1, 1, 0}, 2.0, {-0.3, 0.02, 0.05});
const Eigen::Isometry3d kInstrument = make_pose({1, -0.3, 0.2}, 8.0, {0.25, -0.1, 0.1});
const cv::Rect2d kBox(0, 0, 640 * 0.55, 480 * 0.73);  // 40 % of the view

TEST(MultiMotionInitializer, ThePlainInitialiserTakesTheDominantInstrument) {
  // The failure this exists for: one H/F RANSAC takes the motion with most inliers.
  std::mt19937 rng(5);
  const TwoMotionScene s = make_scene(rng, 240, 360, kBox, kCamera, kInstrument);
  TwoViewOptions o;
  o.seed = 1;
  const TwoViewResult r = initialize_two_view(s.x1, s.x2, test_K(), o);
  ASSERT_TRUE(r.success) << r.reason;
  EXPECT_GT(rotation_error_deg(r.T_2_1.rotation(), kCamera.rotation()), 3.0);
  EXPECT_GT(triangulated_on_object(r, s), r.num_triangulated / 2);
}

TEST(MultiMotionInitializer, WithTheArmsPosesItChoosesTheTissuesMotion) {
  std::mt19937 rng(5);
  const TwoMotionScene s = make_scene(rng, 240, 360, kBox, kCamera, kInstrument);
  MultiMotionOptions o;
  o.two_view.seed = 1;
  // The arm's relative pose, with 1 mm and 0.2 deg of noise.
  const Eigen::Isometry3d noise = make_pose({0.3, 0.2, 1}, 0.2, {0.001, -0.001, 0.0005});
  const MultiMotionResult r =
      initialize_two_view_multi_motion(s.x1, s.x2, test_K(), kImage, o, Eigen::Isometry3d(noise * kCamera));
  ASSERT_TRUE(r.success) << r.reason;
  ASSERT_GE(r.motions.size(), 2u);
  EXPECT_EQ(r.chosen_index, 1);  // the second motion found: fewer matches
  EXPECT_LT(rotation_error_deg(r.chosen.T_2_1.rotation(), kCamera.rotation()), 0.3);
  EXPECT_LT(angle_deg(r.chosen.T_2_1.translation(), kCamera.translation()), 3.0);
  EXPECT_EQ(r.chosen.triangulated.size(), s.x1.size());
  EXPECT_GT(r.chosen.num_triangulated, 150);
  EXPECT_LE(triangulated_on_object(r.chosen, s), 3);
  // The points are the tissue's, in camera 1 (unit translation scale).
  int checked = 0;
  for (std::size_t i = 0; i < s.x1.size(); ++i) {
    if (!r.chosen.triangulated[i]) continue;
    const Eigen::Vector3d p = test_K() * r.chosen.points[i];
    EXPECT_NEAR(p.x() / p.z(), s.x1[i].x, 2.0);
    ++checked;
  }
  EXPECT_EQ(checked, r.chosen.num_triangulated);
}

TEST(MultiMotionInitializer, WithoutKinematicsTheMotionSpreadOverTheViewIsTheTissues) {
  std::mt19937 rng(6);
  const TwoMotionScene s = make_scene(rng, 240, 360, kBox, kCamera, kInstrument);
  MultiMotionOptions o;
  o.two_view.seed = 2;
  const MultiMotionResult r = initialize_two_view_multi_motion(s.x1, s.x2, test_K(), kImage, o);
  ASSERT_TRUE(r.success) << r.reason;
  ASSERT_GE(r.motions.size(), 2u);
  const MotionHypothesis& chosen = r.motions[static_cast<std::size_t>(r.chosen_index)];
  for (const auto& m : r.motions) EXPECT_LE(m.view_coverage, chosen.view_coverage);
  EXPECT_GT(chosen.view_coverage, 0.6);
  EXPECT_LT(rotation_error_deg(r.chosen.T_2_1.rotation(), kCamera.rotation()), 0.3);
  EXPECT_LE(triangulated_on_object(r.chosen, s), 3);
}

TEST(MultiMotionInitializer, AMapOnTheInstrumentAloneIsRefused) {
  // Tissue without texture: every good match is on the instrument.
  std::mt19937 rng(7);
  const TwoMotionScene s = make_scene(rng, 0, 400, kBox, kCamera, kInstrument);
  MultiMotionOptions o;
  o.two_view.seed = 3;
  const MultiMotionResult with_arm = initialize_two_view_multi_motion(s.x1, s.x2, test_K(), kImage, o, kCamera);
  EXPECT_FALSE(with_arm.success);
  EXPECT_NE(with_arm.reason.find("none agrees with the arm's"), std::string::npos) << with_arm.reason;
}

TEST(MultiMotionInitializer, OneMotionGivesThePlainInitialisersResult) {
  // A static scene: the same result, bit for bit, as initialize_two_view.
  std::mt19937 rng(8);
  const TwoMotionScene s = make_scene(rng, 500, 0, cv::Rect2d(0, 0, 0, 0), kCamera, kInstrument);
  MultiMotionOptions o;
  o.two_view.seed = 4;
  const TwoViewResult plain = initialize_two_view(s.x1, s.x2, test_K(), o.two_view);
  const MultiMotionResult multi = initialize_two_view_multi_motion(s.x1, s.x2, test_K(), kImage, o, kCamera);
  ASSERT_TRUE(plain.success) << plain.reason;
  ASSERT_TRUE(multi.success) << multi.reason;
  EXPECT_EQ(multi.motions.size(), 1u);
  EXPECT_TRUE(multi.chosen.T_2_1.isApprox(plain.T_2_1, 0.0));
  EXPECT_EQ(multi.chosen.triangulated, plain.triangulated);
  for (std::size_t i = 0; i < plain.points.size(); ++i) {
    if (plain.triangulated[i]) {
      EXPECT_EQ(multi.chosen.points[i], plain.points[i]);
    }
  }
}

TEST(MultiMotionInitializer, OptionsNameTheBadField) {
  MultiMotionOptions o;
  EXPECT_EQ(o.validate(), "");
  o.max_motions = 0;
  EXPECT_EQ(o.validate(), "max_motions = 0 is below the minimum 1");
  o = MultiMotionOptions{};
  o.min_view_coverage = 1.5;
  EXPECT_NE(o.validate().find("min_view_coverage"), std::string::npos);
}

}  // namespace
}  // namespace mspipe::slam
