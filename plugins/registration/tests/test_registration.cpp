// Global registration and ICP on synthetic surfaces with ground truth (small
// seeded versions of docs/registration.md's 50-trial statistics, which come
// from mspipe_registration_trials), and on PCL's real scans.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <random>

#include "global_registration.hpp"
#include "icp.hpp"
#include "model_io.hpp"
#include "preprocess.hpp"
#include "registration_metrics.hpp"
#include "registration_trials.hpp"
#include "synthetic_surface.hpp"

namespace mspipe::registration {
namespace {

using testing::median;
using testing::TrialCase;
using testing::TrialChain;
using testing::TrialConfig;
using testing::TrialFigures;

TrialFigures trials(TrialConfig c, const char* name) {
  const TrialFigures f = testing::run_trials(c);
  std::cout << name << ": " << testing::summary(f) << "\n";
  return f;
}

// Seeds other than the documented 50-trial runs' (2024), so these are held out.
TEST(GlobalRegistration, RecoversKnownTransformsOnPartialNoisyViews) {
  TrialConfig c;
  c.trials = 8;
  c.seed = 11;
  const TrialFigures f = trials(c, "global + point-to-plane ICP, partial views, noise <= 1 mm");
  EXPECT_GE(f.successes, 7);
  EXPECT_LT(median(f.tre_mm), 1.0);
  EXPECT_LT(median(f.rot_deg), 0.5);
}

TEST(GlobalRegistration, LabelAwareMatchingSeparatesLookAlikeStructures) {
  TrialConfig c;
  c.scenario = TrialCase::kLookAlike;
  c.trials = 8;
  c.seed = 12;
  c.max_noise = 0.5;
  const TrialFigures blind = trials(c, "label-blind, look-alike structures");
  c.labels = true;
  const TrialFigures aware = trials(c, "label-aware, look-alike structures");
  EXPECT_GE(aware.successes, 7);
  EXPECT_GT(aware.successes, blind.successes + 1);
}

TEST(GlobalRegistration, SparseSlamLikeMapWithOutliers) {
  TrialConfig c;
  c.scenario = TrialCase::kSparseMap;
  c.trials = 6;
  c.seed = 13;
  const TrialFigures f = trials(c, "global + ICP, sparse map with 5-10% outliers");
  EXPECT_GE(f.successes, 5);
  EXPECT_LT(median(f.tre_mm), 1.5);
}

TEST(Icp, AloneFailsOnLargeRotationsWhereGlobalSucceeds) {
  TrialConfig c;
  c.trials = 6;
  c.seed = 14;
  c.chain = TrialChain::kIcpOnly;
  const TrialFigures alone = trials(c, "point-to-plane ICP alone");
  c.chain = TrialChain::kGlobalIcp;
  const TrialFigures chained = trials(c, "global + ICP, same trials");
  EXPECT_LE(alone.successes, 3);
  EXPECT_GT(median(alone.tre_mm), 5.0);
  EXPECT_GT(chained.successes, alone.successes + 2);
}

TEST(Icp, PointToPlaneIsMoreAccurateThanPointToPoint) {
  TrialConfig c;
  c.trials = 5;
  c.seed = 15;
  c.max_noise = 0.5;
  const TrialFigures plane = trials(c, "global + point-to-plane ICP");
  c.chain = TrialChain::kGlobalPointToPoint;
  const TrialFigures point = trials(c, "global + point-to-point ICP");
  EXPECT_GE(point.successes, 3);
  EXPECT_LT(median(plane.tre_mm), median(point.tre_mm));
}

TEST(Icp, PointToPlaneConvergesFromNearbyStart) {
  const testing::HeightField field;
  PointCloud model = mesh_to_cloud(field.mesh(1.0));
  PreprocessOptions pre;
  pre.voxel_size = 1.5;
  pre.viewpoint = Eigen::Vector3d(0, 0, 200);
  const PointCloud source = preprocess(model, pre).cloud;
  std::mt19937 rng(3);
  const Eigen::Isometry3d T_gt = testing::random_pose(rng, 5.0, 3.0);
  const testing::View view = testing::partial_view(field, rng, 0.5, 0.8, 0.2, T_gt, false);
  pre.viewpoint = view.camera_in_target;
  const PointCloud target = preprocess(view.cloud, pre).cloud;
  IcpOptions o;
  o.max_correspondence_distance = 6.0;
  o.translation_tolerance = 1e-4;
  o.partial_target = true;
  const RegistrationResult r = icp(source, target, Eigen::Isometry3d::Identity(), o);
  EXPECT_TRUE(r.converged) << r.message;
  EXPECT_GT(r.iterations, 1);
  EXPECT_LT(rotation_error_deg(r.transform, T_gt), 0.2);
  EXPECT_LT(translation_error(r.transform, T_gt), 0.3);
  EXPECT_GT(r.fitness, 0.9);  // of the view's points
  EXPECT_LT(r.inlier_rmse, 1.0);
  // Point-to-point from the same start converges too, less accurately on this smooth surface.
  o.method = IcpMethod::kPointToPoint;
  o.max_iterations = 200;
  const RegistrationResult p = icp(source, target, Eigen::Isometry3d::Identity(), o);
  EXPECT_LT(rotation_error_deg(p.transform, T_gt), 2.0);
}

TEST(Icp, ReportsFailureInsteadOfSilentIdentity) {
  const testing::HeightField field;
  PointCloud model = mesh_to_cloud(field.mesh(2.0));
  PreprocessOptions pre;
  pre.voxel_size = 2.0;
  const PointCloud source = preprocess(model, pre).cloud;
  PointCloud far = source;
  auto moved = std::make_shared<PointCloud::Cloud>(*source.points);
  for (auto& p : moved->points) p.x += 1000.0f;
  far.points = moved;
  IcpOptions o;
  o.max_correspondence_distance = 5.0;
  const RegistrationResult r = icp(source, far, Eigen::Isometry3d::Identity(), o);
  EXPECT_FALSE(r.converged);
  EXPECT_NE(r.message.find("too few correspondences"), std::string::npos) << r.message;
  EXPECT_EQ(r.fitness, 0.0);
}

TEST(Options, ValidationNamesFieldValueAndBound) {
  GlobalOptions g;
  ASSERT_NE(g.validate(), "");  // voxel_size unset
  EXPECT_NE(g.validate().find("voxel_size = 0"), std::string::npos) << g.validate();
  g.voxel_size = 1;
  EXPECT_EQ(g.validate(), "");
  g.normal_max_angle_deg = 200;
  EXPECT_NE(g.validate().find("normal_max_angle_deg = 200"), std::string::npos);
  g.normal_max_angle_deg = 45;
  g.candidates = 0;
  EXPECT_NE(g.validate().find("candidates"), std::string::npos);
  IcpOptions o;
  ASSERT_NE(o.validate(), "");
  EXPECT_NE(o.validate().find("max_correspondence_distance"), std::string::npos);
  o.max_correspondence_distance = 1;
  EXPECT_EQ(o.validate(), "");
  EXPECT_EQ(parse_icp_method("point_to_point"), IcpMethod::kPointToPoint);
  EXPECT_FALSE(parse_icp_method("plane").has_value());
  EXPECT_EQ(parse_partial_cloud("target"), PartialCloud::kTarget);
  EXPECT_FALSE(parse_partial_cloud("both").has_value());
}

PointCloud load_cloud(const std::filesystem::path& p) {
  LoadModelOptions o;
  o.file_unit = "m";
  o.output_unit = "mm";
  return mesh_to_cloud(load_model(p, o));
}

TEST(RealData, Bun0ToBun4WithoutInitialGuess) {
  const std::filesystem::path dir = std::filesystem::path(MSPIPE_SHARED_DATA) / "clouds";
  if (!std::filesystem::exists(dir / "bun0.pcd") || !std::filesystem::exists(dir / "bun4.pcd"))
    GTEST_SKIP() << "missing " << dir << "/bun0.pcd or bun4.pcd";
  const double voxel = 6.0;  // mm: the scans have ~400 points ~7 mm apart
  PreprocessOptions pre;
  pre.voxel_size = voxel;
  pre.outlier_neighbours = 0;
  pre.viewpoint = Eigen::Vector3d(0, 0, 1000);
  const PointCloud source = preprocess(load_cloud(dir / "bun0.pcd"), pre).cloud;
  const PointCloud target = preprocess(load_cloud(dir / "bun4.pcd"), pre).cloud;
  GlobalOptions g;
  g.voxel_size = voxel;
  const RegistrationResult coarse = global_registration(source, target, g);
  IcpOptions o;
  o.max_correspondence_distance = 2 * voxel;
  const RegistrationResult fine = icp(source, target, coarse.transform, o);
  std::cout << "bun0->bun4: global fitness " << coarse.fitness << ", inlier RMSE " << coarse.inlier_rmse << " mm ("
            << coarse.message << ", " << coarse.seconds << " s); ICP fitness " << fine.fitness << ", inlier RMSE "
            << fine.inlier_rmse << " mm, " << fine.iterations << " iterations\n"
            << format_transform(fine.transform);
  EXPECT_TRUE(coarse.converged) << coarse.message;
  EXPECT_GT(coarse.fitness, 0.8);
  EXPECT_GT(fine.fitness, 0.9);
  EXPECT_LT(fine.inlier_rmse, 5.0);  // nearest-neighbour distances between two ~7 mm samplings
  // The scans are about 34 degrees apart about the vertical axis (y).
  const Eigen::AngleAxisd aa(fine.transform.linear());
  EXPECT_NEAR(aa.angle() * 180 / M_PI, 34.0, 3.0);
  EXPECT_GT(std::abs(aa.axis().y()), 0.95);
}

TEST(RealData, ChefIntoTheClutteredRs1SceneWithoutInitialGuess) {
  const std::filesystem::path dir = std::filesystem::path(MSPIPE_SHARED_DATA) / "clouds";
  if (!std::filesystem::exists(dir / "chef.pcd") || !std::filesystem::exists(dir / "rs1.pcd"))
    GTEST_SKIP() << "missing " << dir << "/chef.pcd or rs1.pcd";
  const double voxel = 5.0;  // mm, PCL's own tutorial leaf size for these clouds
  PreprocessOptions pre;
  pre.voxel_size = voxel;
  pre.outlier_neighbours = 0;
  pre.viewpoint = Eigen::Vector3d::Zero();  // both clouds are in their sensor's frame
  const PointCloud object = preprocess(load_cloud(dir / "chef.pcd"), pre).cloud;
  const PointCloud scene = preprocess(load_cloud(dir / "rs1.pcd"), pre).cloud;
  GlobalOptions g;
  g.voxel_size = voxel;
  const RegistrationResult coarse = global_registration(object, scene, g);
  IcpOptions o;
  o.max_correspondence_distance = 2.5 * voxel;
  const RegistrationResult fine = icp(object, scene, coarse.transform, o);
  std::cout << "chef->rs1: global fitness " << coarse.fitness << ", inlier RMSE " << coarse.inlier_rmse << " mm ("
            << coarse.message << ", " << coarse.seconds << " s); ICP fitness " << fine.fitness << ", inlier RMSE "
            << fine.inlier_rmse << " mm\n"
            << format_transform(fine.transform);
  EXPECT_TRUE(coarse.converged) << coarse.message;
  EXPECT_TRUE(fine.converged) << fine.message;
  // The chef stands behind another figure in rs1: about 40% of its points are visible there.
  EXPECT_GT(fine.fitness, 0.38);
  EXPECT_LT(fine.inlier_rmse, 6.0);
  // Checked by overlaying the registered chef on the scene: it stands ~70 mm deeper, turned ~90 deg about z
  // and ~180 deg about x (the two clouds come from sensors facing opposite ways).
  EXPECT_NEAR(fine.transform.linear()(2, 2), -1.0, 0.05);
  EXPECT_NEAR(std::abs(fine.transform.linear()(0, 1)), 1.0, 0.05);
}

}  // namespace
}  // namespace mspipe::registration
