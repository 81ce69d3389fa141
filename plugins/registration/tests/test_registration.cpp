// Global registration and ICP on synthetic surfaces with ground truth, and on
// PCL's bunny scans.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <random>

#include "global_registration.hpp"
#include "icp.hpp"
#include "model_io.hpp"
#include "preprocess.hpp"
#include "registration_metrics.hpp"
#include "synthetic_surface.hpp"

namespace mspipe::registration {
namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

struct TrialFigures {
  int successes = 0;
  int trials = 0;
  std::vector<double> rot, trans, tre, seconds;
};

enum class Chain { kGlobalIcp, kIcpOnly, kGlobalPointToPoint };

TrialFigures run_trials(int trials, Chain chain, bool labels = false) {
  const testing::HeightField field;
  const TriangleMesh model = field.mesh(1.0);
  std::vector<Eigen::Vector3d> tre_points;
  for (const auto& v : model.vertices) tre_points.push_back(v.cast<double>());
  PointCloud model_cloud = mesh_to_cloud(model);
  if (!labels) model_cloud.labels.clear();
  const char* voxel_env = std::getenv("MSPIPE_REGISTRATION_VOXEL");
  const double voxel = voxel_env ? std::atof(voxel_env) : 3.0;
  PreprocessOptions pre;
  pre.voxel_size = voxel;
  pre.viewpoint = Eigen::Vector3d(0, 0, 200);
  if (const char* f = std::getenv("MSPIPE_REGISTRATION_NORMAL_FACTOR")) pre.normal_radius = std::atof(f) * voxel;
  const char* smoothing_env = std::getenv("MSPIPE_REGISTRATION_SMOOTHING");
  const double smoothing = smoothing_env ? std::atof(smoothing_env) : 2.0;  // MLS radius / voxel
  const PointCloud source = preprocess(model_cloud, pre).cloud;
  const char* noise_env = std::getenv("MSPIPE_REGISTRATION_MAX_NOISE");
  const double max_noise = noise_env ? std::atof(noise_env) : 1.0;  // mm, Gaussian sigma per axis
  TrialFigures figures;
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> u(0, 1);
  for (int t = 0; t < trials; ++t) {
    const Eigen::Isometry3d T_gt = testing::random_pose(rng, 90.0, 50.0);
    const double fraction = 0.2 + 0.3 * u(rng), noise = u(rng) * max_noise;
    const testing::View view = testing::partial_view(field, rng, fraction, 0.8, noise, T_gt, labels);
    PreprocessOptions tpre = pre;
    tpre.viewpoint = view.camera_in_target;
    tpre.smoothing_radius = smoothing * voxel;  // the noisy view only
    const PointCloud target = preprocess(view.cloud, tpre).cloud;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    double seconds = 0;
    if (chain != Chain::kIcpOnly) {
      GlobalOptions g;
      g.voxel_size = voxel;
      g.use_labels = labels;
      if (std::getenv("MSPIPE_REGISTRATION_DIAGNOSTICS")) g.diagnostic_groundtruth = T_gt;
      const RegistrationResult r = global_registration(source, target, g);
      if (std::getenv("MSPIPE_REGISTRATION_DIAGNOSTICS"))
        std::cout << "fraction " << fraction << " noise " << noise << " angle "
                  << Eigen::AngleAxisd(T_gt.linear()).angle() * 180 / M_PI << ": " << r.message << "\n";
      T = r.transform;
      seconds += r.seconds;
    }
    IcpOptions o;
    o.max_correspondence_distance = chain == Chain::kIcpOnly ? 20.0 : 2.0 * voxel;
    o.partial_target = true;
    o.method = chain == Chain::kGlobalPointToPoint ? IcpMethod::kPointToPoint : IcpMethod::kPointToPlane;
    const RegistrationResult r = icp(source, target, T, o);
    seconds += r.seconds;
    figures.rot.push_back(rotation_error_deg(r.transform, T_gt));
    figures.trans.push_back(translation_error(r.transform, T_gt));
    figures.tre.push_back(tre_rmse(r.transform, T_gt, tre_points));
    figures.seconds.push_back(seconds);
    if (figures.tre.back() < 2.0) ++figures.successes;
    ++figures.trials;
  }
  return figures;
}

int trial_count() {
  const char* env = std::getenv("MSPIPE_REGISTRATION_TRIALS");  // 50 for the documented figures
  return env ? std::max(1, std::atoi(env)) : 10;
}

void print(const char* name, const TrialFigures& f) {
  std::cout << name << ": success " << f.successes << "/" << f.trials << ", median rot " << median(f.rot)
            << " deg, trans " << median(f.trans) << " mm, TRE " << median(f.tre) << " mm, time " << median(f.seconds)
            << " s\n";
}

TEST(GlobalRegistration, RecoversKnownTransformsOnPartialNoisyViews) {
  const TrialFigures f = run_trials(trial_count(), Chain::kGlobalIcp);
  print("global+point-to-plane ICP", f);
  // Measured: 7/10 here, 50 trials in docs/registration.md. Failures are the noisiest, smallest views.
  EXPECT_GE(f.successes, static_cast<int>(0.6 * f.trials));
  EXPECT_LT(median(f.tre), 1.0);
}

TEST(GlobalRegistration, LabelAwareMatchingRecoversKnownTransforms) {
  const TrialFigures f = run_trials(std::min(trial_count(), 5), Chain::kGlobalIcp, true);
  print("label-aware global+ICP", f);
  EXPECT_GE(f.successes, static_cast<int>(0.8 * f.trials));
}

TEST(Icp, AloneFailsOnLargeRotationsWhereGlobalSucceeds) {
  const TrialFigures f = run_trials(std::min(trial_count(), 5), Chain::kIcpOnly);
  print("point-to-plane ICP alone", f);
  EXPECT_LT(f.successes, f.trials);
}

TEST(Icp, PointToPointAfterGlobalForComparison) {
  const TrialFigures f = run_trials(std::min(trial_count(), 5), Chain::kGlobalPointToPoint);
  print("global+point-to-point ICP", f);
  EXPECT_GE(f.successes, static_cast<int>(0.4 * f.trials));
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
  o.partial_target = true;
  const RegistrationResult r = icp(source, target, Eigen::Isometry3d::Identity(), o);
  EXPECT_TRUE(r.converged) << r.message;
  EXPECT_GT(r.iterations, 0);
  EXPECT_LT(rotation_error_deg(r.transform, T_gt), 0.2);
  EXPECT_LT(translation_error(r.transform, T_gt), 0.3);
  EXPECT_GT(r.fitness, 0.9);  // of the view's points
  EXPECT_LT(r.inlier_rmse, 1.0);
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
  EXPECT_FALSE(r.message.empty());
}

TEST(Options, Validation) {
  GlobalOptions g;
  EXPECT_TRUE(g.validate().has_value());  // voxel_size unset
  g.voxel_size = 1;
  EXPECT_FALSE(g.validate().has_value());
  g.normal_max_angle_deg = 200;
  EXPECT_TRUE(g.validate().has_value());
  IcpOptions o;
  EXPECT_TRUE(o.validate().has_value());
  o.max_correspondence_distance = 1;
  EXPECT_FALSE(o.validate().has_value());
  EXPECT_EQ(parse_icp_method("point_to_point"), IcpMethod::kPointToPoint);
  EXPECT_FALSE(parse_icp_method("plane").has_value());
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
}

}  // namespace
}  // namespace mspipe::registration
