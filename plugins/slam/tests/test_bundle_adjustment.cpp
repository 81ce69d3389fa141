// Pose optimisation and bundle adjustment against ground truth: perturbed
// starts, pixel noise, planted outliers, mono and stereo observations.
#include <gtest/gtest.h>

#include <memory>
#include <random>

#include <ceres/gradient_checker.h>

#include "geometry/bundle_adjustment.hpp"
#include "geometry/reprojection_cost.hpp"
#include "geometry_scene.hpp"

namespace mspipe::slam {
namespace {

using testing::make_pose;
using testing::project;
using testing::random_perturbation;
using testing::rotation_error_deg;
using testing::test_K;

PinholeIntrinsics intrinsics() {
  const Eigen::Matrix3d K = test_K();
  return {K(0, 0), K(1, 1), K(0, 2), K(1, 2), K(0, 0) * 0.1};  // 10 cm stereo baseline
}

/// A noisy observation of X_w by camera T_c_w (stereo when asked), at a random pyramid level.
Observation observe(std::mt19937& rng, const Eigen::Isometry3d& T_c_w, const Eigen::Vector3d& X_w, bool stereo) {
  std::normal_distribution<double> g(0, 1);
  std::uniform_int_distribution<int> level_of(0, 3);
  const PinholeIntrinsics k = intrinsics();
  const double sigma2 = std::pow(1.44, level_of(rng));
  const double sigma = 0.5 * std::sqrt(sigma2);  // 0.5 px at level 0
  const Eigen::Vector3d p = T_c_w * X_w;
  Observation o;
  o.pixel = project(test_K(), T_c_w, X_w) + sigma * Eigen::Vector2d(g(rng), g(rng));
  if (stereo) o.right_u = o.pixel.x() - k.bf / p.z() + sigma * g(rng);
  o.inv_sigma2 = 1.0 / sigma2;
  return o;
}

/// Moves an observation far from where its point projects.
void corrupt(std::mt19937& rng, Observation* o) {
  std::uniform_real_distribution<double> u(0, 1);
  const double angle = 2 * EIGEN_PI * u(rng), distance = 20 + 30 * u(rng);
  o->pixel += distance * Eigen::Vector2d(std::cos(angle), std::sin(angle));
  if (!std::isnan(o->right_u)) o->right_u = o->pixel.x() - 5.0;
}

TEST(ReprojectionCost, AnalyticJacobiansMatchNumericDifferentiation) {
  std::mt19937 rng(40);
  const detail::PoseManifold pose_manifold;
  const std::vector<const ceres::Manifold*> with_point{&pose_manifold, nullptr}, pose_only{&pose_manifold};
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Isometry3d T = random_perturbation(rng, 40.0, 0.5);
    const Eigen::Vector3d X = testing::random_visible_point(rng, T, 1.0, 5.0);
    double pose[7];
    detail::pose_to_block(T.rotation(), T.translation(), pose);
    double point[3] = {X.x(), X.y(), X.z()};
    for (const bool stereo : {false, true}) {
      Observation o = observe(rng, T, X, stereo);
      o.pixel += Eigen::Vector2d(3, -2);  // away from the minimum: non-zero residuals
      const detail::ReprojectionCost cost(o, intrinsics());
      const detail::ReprojectionCost fixed(o, intrinsics(), &X);
      ceres::GradientChecker checker(&cost, &with_point, ceres::NumericDiffOptions{});
      ceres::GradientChecker fixed_checker(&fixed, &pose_only, ceres::NumericDiffOptions{});
      const double* parameters[2] = {pose, point};
      ceres::GradientChecker::ProbeResults results;
      EXPECT_TRUE(checker.Probe(parameters, 1e-6, &results)) << results.error_log;
      EXPECT_TRUE(fixed_checker.Probe(parameters, 1e-6, &results)) << results.error_log;
    }
  }
}

TEST(PoseOptimization, RecoversThePoseAndMarksPlantedOutliers) {
  std::mt19937 rng(41);
  const Eigen::Isometry3d T = make_pose({0.2, 1, -0.1}, 15.0, {0.2, 0.1, -0.3});
  std::vector<Eigen::Vector3d> points;
  std::vector<Observation> observations;
  std::vector<bool> planted;
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 300; ++i) {
    points.push_back(testing::random_visible_point(rng, T, 1.5, 6.0));
    observations.push_back(observe(rng, T, points.back(), i % 3 == 0));
    planted.push_back(u(rng) < 0.2);
    if (planted.back()) corrupt(rng, &observations.back());
  }
  const Eigen::Isometry3d start = random_perturbation(rng, 3.0, 0.08) * T;
  const PoseOptimizationResult r = optimize_pose(start, points, observations, intrinsics());
  EXPECT_LT(rotation_error_deg(r.T_camera_world.rotation(), T.rotation()), 0.05);
  EXPECT_LT((r.T_camera_world.translation() - T.translation()).norm(), 0.005);
  int missed = 0, false_alarms = 0, num_planted = 0;
  for (std::size_t i = 0; i < planted.size(); ++i) {
    num_planted += planted[i];
    missed += planted[i] && r.inliers[i];
    false_alarms += !planted[i] && !r.inliers[i];
  }
  EXPECT_GT(num_planted, 40);
  EXPECT_EQ(missed, 0);
  EXPECT_LE(false_alarms, 20);  // 95 % bounds: about 5 % of ~240 good observations
  EXPECT_EQ(r.num_inliers, static_cast<int>(std::count(r.inliers.begin(), r.inliers.end(), true)));
}

TEST(PoseOptimization, PointBehindTheCameraIsAnOutlierAndBadInputThrows) {
  std::mt19937 rng(42);
  const Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> points;
  std::vector<Observation> observations;
  for (int i = 0; i < 50; ++i) {
    points.push_back(testing::random_visible_point(rng, T, 2.0, 5.0));
    observations.push_back(observe(rng, T, points.back(), false));
  }
  points[7].z() = -points[7].z();
  const PoseOptimizationResult r = optimize_pose(T, points, observations, intrinsics());
  EXPECT_FALSE(r.inliers[7]);
  EXPECT_GE(r.num_inliers, 40);
  EXPECT_THROW(optimize_pose(T, std::vector<Eigen::Vector3d>(49), observations, intrinsics()), std::invalid_argument);
  PinholeIntrinsics mono = intrinsics();
  mono.bf = 0;
  observations[0].right_u = 100;
  EXPECT_THROW(optimize_pose(T, points, observations, mono), std::invalid_argument);
}

struct Problem {
  std::vector<Eigen::Isometry3d> cameras;
  std::vector<Eigen::Vector3d> points;
  std::vector<Observation> observations;
  std::vector<bool> planted;
};

/// Cameras on an arc looking at a cloud of points; every camera sees every
/// point in its field of view.
Problem make_problem(std::mt19937& rng, int num_cameras, int num_points, double stereo_fraction, double outliers) {
  Problem p;
  for (int c = 0; c < num_cameras; ++c)
    p.cameras.push_back(make_pose({0, 1, 0}, -2.0 * c, {-0.15 * c, 0.02 * c, 0.01 * c}));
  std::uniform_real_distribution<double> u(0, 1);
  while (static_cast<int>(p.points.size()) < num_points) {
    const Eigen::Vector3d X = testing::random_visible_point(rng, p.cameras[num_cameras / 2], 3.0, 7.0);
    const int point = static_cast<int>(p.points.size());
    int seen = 0;
    std::vector<Observation> obs;
    for (int c = 0; c < num_cameras; ++c) {
      if ((p.cameras[c] * X).z() <= 0 || !testing::in_image(project(test_K(), p.cameras[c], X))) continue;
      Observation o = observe(rng, p.cameras[c], X, u(rng) < stereo_fraction);
      o.camera = c;
      o.point = point;
      obs.push_back(o);
      ++seen;
    }
    if (seen < 2) continue;
    p.points.push_back(X);
    for (Observation& o : obs) {
      // A point seen twice can absorb an outlier along its epipolar line:
      // plant outliers where they are detectable.
      const bool bad = seen >= 4 && u(rng) < outliers;
      if (bad) corrupt(rng, &o);
      p.observations.push_back(o);
      p.planted.push_back(bad);
    }
  }
  return p;
}

struct Errors {
  double rotation_deg = 0, position = 0, median_point = 0;
};

/// Worst camera and median point differences between a solution and reference poses and points.
Errors errors(const BundleAdjustment& ba, const std::vector<Eigen::Isometry3d>& cameras,
              const std::vector<Eigen::Vector3d>& points) {
  Errors e;
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    const Eigen::Isometry3d T = ba.camera(static_cast<int>(c));
    e.rotation_deg = std::max(e.rotation_deg, rotation_error_deg(T.rotation(), cameras[c].rotation()));
    e.position = std::max(e.position, (T.inverse().translation() - cameras[c].inverse().translation()).norm());
  }
  std::vector<double> d;
  for (std::size_t i = 0; i < points.size(); ++i) d.push_back((ba.point(static_cast<int>(i)) - points[i]).norm());
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  e.median_point = d[d.size() / 2];
  return e;
}

/// Runs the same problem from `cameras`/`points` starts; returns the solved adjustment.
std::unique_ptr<BundleAdjustment> solve_from(const Problem& p, const std::vector<Eigen::Isometry3d>& cameras,
                                             const std::vector<Eigen::Vector3d>& points, int num_fixed,
                                             BundleAdjustmentReport* report) {
  auto ba = std::make_unique<BundleAdjustment>(intrinsics());
  for (std::size_t c = 0; c < cameras.size(); ++c) ba->add_camera(cameras[c], static_cast<int>(c) < num_fixed);
  for (const auto& X : points) ba->add_point(X);
  for (const auto& o : p.observations) ba->add_observation(o);
  BundleAdjustmentOptions options;
  options.max_iterations = 50;
  *report = ba->solve(options);
  return ba;
}

/// The BA from a perturbed start must reach the optimum it reaches from the
/// ground truth (the maximum-likelihood estimate: it differs from the truth
/// only by what the noise leaves undetermined), and that optimum must be
/// near the truth.
void check_convergence(std::mt19937& rng, const Problem& p, int num_fixed, double max_point_error) {
  std::normal_distribution<double> g(0, 1);
  std::vector<Eigen::Isometry3d> start;
  for (std::size_t c = 0; c < p.cameras.size(); ++c)
    start.push_back(static_cast<int>(c) < num_fixed ? p.cameras[c]
                                                    : random_perturbation(rng, 1.0, 0.05) * p.cameras[c]);
  std::vector<Eigen::Vector3d> start_points;
  for (const auto& X : p.points) start_points.push_back(X + 0.05 * Eigen::Vector3d(g(rng), g(rng), g(rng)));

  BundleAdjustmentReport reference_report, report;
  const auto reference = solve_from(p, p.cameras, p.points, num_fixed, &reference_report);
  std::vector<Eigen::Isometry3d> optimum;
  std::vector<Eigen::Vector3d> optimum_points;
  for (std::size_t c = 0; c < p.cameras.size(); ++c) optimum.push_back(reference->camera(static_cast<int>(c)));
  for (std::size_t i = 0; i < p.points.size(); ++i) optimum_points.push_back(reference->point(static_cast<int>(i)));

  BundleAdjustment before(intrinsics());
  for (const auto& T : start) before.add_camera(T, true);
  for (const auto& X : start_points) before.add_point(X);
  const Errors initial = errors(before, p.cameras, p.points);
  const auto ba = solve_from(p, start, start_points, num_fixed, &report);
  ASSERT_TRUE(report.usable) << report.summary;
  EXPECT_LT(report.final_cost, report.initial_cost);
  const Errors to_optimum = errors(*ba, optimum, optimum_points);
  const Errors to_truth = errors(*ba, p.cameras, p.points);
  EXPECT_GT(initial.rotation_deg, 0.5);
  EXPECT_GT(initial.position, 0.02);
  // Both runs stop at Ceres' default tolerances: the same optimum to within
  // a small fraction of the distance to the truth.
  EXPECT_LT(to_optimum.rotation_deg, 5e-3) << report.summary;
  EXPECT_LT(to_optimum.position, 1e-3) << report.summary;
  EXPECT_LT(to_optimum.median_point, 2e-3) << report.summary;
  EXPECT_LT(to_truth.rotation_deg, 0.1) << report.summary;
  EXPECT_LT(to_truth.position, 0.01) << report.summary;
  EXPECT_LT(to_truth.median_point, max_point_error) << report.summary;
  for (int c = 0; c < num_fixed; ++c) EXPECT_TRUE(ba->camera(c).matrix().isApprox(p.cameras[c].matrix(), 1e-12));

  int missed = 0, false_alarms = 0, good = 0, planted = 0;
  for (std::size_t i = 0; i < p.planted.size(); ++i) {
    missed += p.planted[i] && !report.outliers[i];
    false_alarms += !p.planted[i] && report.outliers[i];
    good += !p.planted[i];
    planted += p.planted[i];
  }
  EXPECT_GT(planted, 30);
  // From a start ~10 px off, a point can settle where one outlier and one
  // good ray meet (a local minimum of that point alone); allow one such.
  EXPECT_LE(missed, 1);
  EXPECT_LT(false_alarms, 0.08 * good);
  EXPECT_EQ(report.num_outliers, static_cast<int>(std::count(report.outliers.begin(), report.outliers.end(), true)));
}

TEST(BundleAdjustment, ConvergesFromAPerturbedStartWithAFixedFirstCamera) {
  // Mono and stereo observations (the stereo ones fix the scale), 3 % outliers.
  std::mt19937 rng(43);
  const Problem p = make_problem(rng, 6, 400, 0.3, 0.03);
  check_convergence(rng, p, 1, 0.05);
}

TEST(BundleAdjustment, MonocularWithTwoFixedCameras) {
  // Monocular BA has a free scale: two fixed cameras pin it, as the fixed
  // keyframes around a local BA window do.
  std::mt19937 rng(44);
  const Problem p = make_problem(rng, 6, 300, 0.0, 0.03);
  check_convergence(rng, p, 2, 0.05);
}

TEST(BundleAdjustment, FixedPointsStayAndBadIndicesThrow) {
  BundleAdjustment ba(intrinsics());
  ba.add_camera(Eigen::Isometry3d::Identity(), false);
  const int fixed_point = ba.add_point({0.1, 0.2, 3.0}, true);
  Observation o;
  o.camera = 0;
  o.point = fixed_point;
  o.pixel = {350, 280};  // not where the point projects
  ba.add_observation(o);
  ba.solve();
  EXPECT_EQ(ba.point(fixed_point), Eigen::Vector3d(0.1, 0.2, 3.0));
  o.point = 5;
  EXPECT_THROW(ba.add_observation(o), std::invalid_argument);
  o.point = 0;
  o.camera = -1;
  EXPECT_THROW(ba.add_observation(o), std::invalid_argument);
  o.camera = 0;
  o.inv_sigma2 = 0;
  EXPECT_THROW(ba.add_observation(o), std::invalid_argument);
  BundleAdjustmentOptions bad;
  bad.max_iterations = 0;
  EXPECT_THROW(ba.solve(bad), std::invalid_argument);
}

}  // namespace
}  // namespace mspipe::slam
