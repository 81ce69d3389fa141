#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "dynamic/filter_catalog.hpp"
#include "dynamic/reprojection_filter.hpp"
#include "mspipe/error.hpp"
#include "synthetic_filter_input.hpp"
#include "two_view_fixture.hpp"

namespace mspipe::slam {
namespace {

using testing::make_two_view;
using testing::two_view_input;

std::vector<Eigen::Vector2d> shifts(std::size_t n, std::size_t every, double px, std::uint64_t seed) {
  std::vector<Eigen::Vector2d> s(n, Eigen::Vector2d::Zero());
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> angle(0, 2 * M_PI);
  for (std::size_t i = 0; i < n; i += every) {
    const double a = angle(rng);
    s[i] = px * Eigen::Vector2d(std::cos(a), std::sin(a));
  }
  return s;
}

// Map points that moved 5 px (in any direction) are flagged; static ones
// (0.3 px noise) are not; the PnP pose is the true one.
TEST(ReprojectionFilter, FlagsMovedMapPointsUnderThePnpPose) {
  const auto v = make_two_view(400, {0.1, 0.02, 0.04}, 3.0, 21);
  const auto s = shifts(v.points.size(), 6, 5.0, 22);
  const FeatureFilterInput in = two_view_input(v, s, 0.3, 23);
  ReprojectionOptions o;
  o.pose.source = PoseSource::kPnp;
  ReprojectionFilter filter(o);
  FeatureFilterVerdict verdict;
  filter.evaluate(in, verdict);
  const RobustPose& pose = filter.last_result().pose;
  ASSERT_TRUE(pose.valid);
  EXPECT_STREQ(pose.source, "pnp");
  const Eigen::Isometry3d dT = pose.T_camera_world * v.T_cw_current.inverse();
  EXPECT_LT(dT.translation().norm(), 0.003);
  EXPECT_LT(Eigen::AngleAxisd(dT.linear()).angle(), 0.002);
  int misses = 0, false_alarms = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(verdict.tested[i], 1);
    if (i % 6 == 0)
      misses += !verdict.dynamic[i];
    else
      false_alarms += verdict.dynamic[i];
  }
  EXPECT_EQ(misses, 0);
  EXPECT_EQ(false_alarms, 0);
}

// A rigid object carrying most of the map-point matches moved: PnP's largest
// consensus is the object's pose. Suspected by earlier evidence (a semantic
// filter), it is left out of the pose: the pose is the camera's, and the
// object's points are still judged, and flagged.
TEST(ReprojectionFilter, SuspectedPointsAreJudgedButNotPosedFrom) {
  const auto v = make_two_view(300, {0.1, 0.02, 0.04}, 3.0, 31);
  FeatureFilterInput in = two_view_input(v, std::vector<Eigen::Vector2d>(300, Eigen::Vector2d::Zero()), 0.3, 32);
  Eigen::Isometry3d moved = Eigen::Isometry3d::Identity();  // where the object was, relative to where it is
  moved.linear() = Eigen::AngleAxisd(0.07, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  moved.translation() = Eigen::Vector3d(0.04, -0.03, 0.05);
  std::vector<std::uint8_t> suspected(300, 0);
  for (std::size_t i = 120; i < 300; ++i) {
    in.map_point_world[i] = moved * v.points[i];
    suspected[i] = 1;
  }
  ReprojectionOptions o;
  o.pose.source = PoseSource::kPnp;
  auto pose_error_m = [&](const RobustPose& p) {
    return (p.T_camera_world * v.T_cw_current.inverse()).translation().norm();
  };
  const RobustPose blind = robust_pose(in, o.pose);
  ASSERT_TRUE(blind.valid);
  EXPECT_GT(pose_error_m(blind), 0.02) << "without the suspicion the object's pose wins";
  in.suspected_dynamic = suspected;
  ReprojectionFilter filter(o);
  FeatureFilterVerdict verdict;
  filter.evaluate(in, verdict);
  ASSERT_TRUE(filter.last_result().pose.valid);
  EXPECT_LT(pose_error_m(filter.last_result().pose), 0.003);
  int static_flagged = 0, object_flagged = 0;
  for (std::size_t i = 0; i < 300; ++i) {
    EXPECT_EQ(verdict.tested[i], 1);
    (i < 120 ? static_flagged : object_flagged) += verdict.dynamic[i];
  }
  EXPECT_EQ(static_flagged, 0);
  EXPECT_GT(object_flagged, 170);
  // Fewer than min_matches unsuspected: every match is used, as without suspicion.
  std::fill(in.suspected_dynamic.begin(), in.suspected_dynamic.begin() + 115, 1);
  EXPECT_LT((robust_pose(in, o.pose).T_camera_world * blind.T_camera_world.inverse()).translation().norm(), 1e-9);
}

TEST(ReprojectionFilter, UsesThePredictedPoseWhenPnpIsImpossible) {
  const auto v = make_two_view(10, {0.1, 0.0, 0.0}, 2.0, 24);  // fewer than min_matches 12
  const auto s = shifts(v.points.size(), 2, 6.0, 25);
  FeatureFilterInput in = two_view_input(v, s, 0.2, 26);
  ReprojectionFilter filter(ReprojectionOptions{});
  FeatureFilterVerdict verdict;
  filter.evaluate(in, verdict);
  EXPECT_FALSE(filter.last_result().pose.valid) << "no PnP and no prediction: no verdict";
  for (std::uint8_t t : verdict.tested) EXPECT_EQ(t, 0);

  in.has_predicted_pose = true;
  in.T_camera_world_predicted = v.T_cw_current;
  filter.evaluate(in, verdict);
  EXPECT_STREQ(filter.last_result().pose.source, "predicted");
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_EQ(verdict.dynamic[i], i % 2 == 0 ? 1 : 0) << i;

  // A map point behind the camera is not judged.
  in.map_point_world[1] = v.T_cw_current.inverse() * Eigen::Vector3d(0, 0, -1);
  filter.evaluate(in, verdict);
  EXPECT_EQ(verdict.tested[1], 0);
}

// A prediction close enough to have a consensus is where RANSAC would end:
// PnP refines from it and reaches RANSAC's pose; a prediction far off falls
// back to RANSAC, with the same answer.
TEST(ReprojectionFilter, PnpStartsFromAPredictionWithAConsensus) {
  const auto v = make_two_view(400, {0.1, 0.02, 0.04}, 3.0, 41);
  const auto s = shifts(v.points.size(), 6, 5.0, 42);
  FeatureFilterInput in = two_view_input(v, s, 0.3, 43);
  RobustPoseOptions ransac_only;
  ransac_only.source = PoseSource::kPnp;
  ransac_only.prediction_inlier_ratio = 1;  // no prediction has every match within 3 px here
  auto offset = [&](double angle, double shift) {
    Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
    d.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d(0.2, 1.0, -0.4).normalized()).toRotationMatrix();
    d.translation() = Eigen::Vector3d(shift, -shift, 0.5 * shift);
    return d * v.T_cw_current;
  };
  in.has_predicted_pose = true;
  in.T_camera_world_predicted = offset(0.0005, 0.002);
  const RobustPose reference = robust_pose(in, ransac_only);
  ASSERT_TRUE(reference.valid);
  EXPECT_FALSE(reference.pnp_from_prediction);
  RobustPoseOptions guided = ransac_only;
  guided.prediction_inlier_ratio = RobustPoseOptions().prediction_inlier_ratio;
  const RobustPose near = robust_pose(in, guided);
  ASSERT_TRUE(near.valid);
  EXPECT_TRUE(near.pnp_from_prediction);
  EXPECT_EQ(near.inliers, reference.inliers);
  const Eigen::Isometry3d d_near = near.T_camera_world * reference.T_camera_world.inverse();
  EXPECT_LT(d_near.translation().norm(), 1e-7);
  EXPECT_LT(Eigen::AngleAxisd(d_near.linear()).angle(), 1e-8);
  in.T_camera_world_predicted = offset(0.05, 0.02);  // tens of pixels off
  const RobustPose far = robust_pose(in, guided);
  ASSERT_TRUE(far.valid);
  EXPECT_FALSE(far.pnp_from_prediction);
  EXPECT_LT((far.T_camera_world * reference.T_camera_world.inverse()).translation().norm(), 1e-9);
  guided.prediction_inlier_ratio = 0.5;
  EXPECT_EQ(guided.validate(), "prediction_inlier_ratio = 0.5 is outside (0.5, 1]");
}

// Higher pyramid octaves are located less precisely: the bound grows with them.
TEST(ReprojectionFilter, TheBoundGrowsWithTheOctave) {
  const auto v = make_two_view(100, {0.1, 0.02, 0.04}, 3.0, 27);
  auto s = shifts(v.points.size(), 1000, 0, 28);
  s[0] = Eigen::Vector2d(3.0, 0.0);  // above 2.45 px (octave 0), below 2.45 * 1.2^3 = 4.2 px
  FeatureFilterInput in = two_view_input(v, s, 0.0, 29);
  ReprojectionOptions o;
  o.pose.source = PoseSource::kPnp;
  ReprojectionFilter filter(o);
  FeatureFilterVerdict verdict;
  filter.evaluate(in, verdict);
  EXPECT_EQ(verdict.dynamic[0], 1);
  in.keypoints[0].octave = 3;
  filter.evaluate(in, verdict);
  EXPECT_EQ(verdict.dynamic[0], 0);
}

TEST(ReprojectionFilter, OptionsAreCheckedAndMadeFromParameters) {
  ReprojectionOptions o;
  o.chi2 = -1;
  EXPECT_EQ(o.validate(), "chi2 = -1 must be > 0");
  o = ReprojectionOptions();
  o.pose.refine_threshold_px = 5;
  EXPECT_EQ(o.validate(), "refine_threshold_px = 5 is outside (0, ransac_threshold_px = 3]");
  EXPECT_THROW(ReprojectionFilter{o}, std::invalid_argument);
  EXPECT_THROW(parse_pose_source("guess"), std::invalid_argument);
  const auto sel = parse_feature_filter_params({"reprojection"}, {"reprojection.pose=predicted"});
  EXPECT_NE(dynamic_cast<ReprojectionFilter*>(make_feature_filter("reprojection", sel[0].params).get()), nullptr);
  EXPECT_THROW(parse_feature_filter_params({"reprojection"}, {"reprojection.pose=guess"}), ConfigError);
}

// The synthetic endoscope, map points a third of a second old: instrument
// map points that moved more than 5 px are rejected, tissue ones are not.
TEST(ReprojectionFilter, SyntheticInstrumentsAgainstGroundTruth) {
  for (const char* pose : {"auto", "pnp"}) {
    int detectable = 0, detected = 0, statics = 0, false_alarms = 0;
    for (const auto& pair : testing::shared_pairs(10)) {
      ReprojectionOptions o;
      o.pose.source = parse_pose_source(pose);
      ReprojectionFilter filter(o);
      FeatureFilterVerdict verdict;
      filter.evaluate(pair->input, verdict);
      ASSERT_TRUE(filter.last_result().pose.valid);
      for (std::size_t i = 0; i < pair->truth.size(); ++i) {
        if (!verdict.tested[i]) continue;
        if (pair->truth[i] == testing::kStatic) {
          ++statics;
          false_alarms += verdict.dynamic[i];
        } else if (pair->truth[i] == testing::kDynamic && pair->motion_px[i] > 5.0) {
          ++detectable;
          detected += verdict.dynamic[i];
        }
      }
    }
    ASSERT_GT(detectable, 100) << pose;
    EXPECT_GE(static_cast<double>(detected) / detectable, 0.9) << pose << ": " << detected << "/" << detectable;
    EXPECT_LT(static_cast<double>(false_alarms) / statics, 0.02) << pose << ": " << false_alarms << "/" << statics;
  }
}

}  // namespace
}  // namespace mspipe::slam
