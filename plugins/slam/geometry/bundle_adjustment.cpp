#include "geometry/bundle_adjustment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <ceres/ceres.h>

#include "geometry/ceres_pose.hpp"
#include "geometry/reprojection_cost.hpp"

namespace mspipe::slam {

namespace {

using detail::PoseManifold;
using detail::ReprojectionCost;

constexpr int kMaxDenseSchurCameras = 64;      // beyond, the reduced camera system is solved sparse
constexpr int kMinPoseRoundObservations = 10;  // ORB-SLAM stops the pose rounds below this

using detail::is_stereo;

/// The whitened squared error of an observation, or infinity when its point
/// is behind the camera.
double chi2(const Observation& o, const PinholeIntrinsics& k, const double* pose, const Eigen::Vector3d& point) {
  double r[3] = {0, 0, 0};
  if (!detail::reprojection_residual(o.pixel.x(), o.pixel.y(), o.right_u, std::sqrt(o.inv_sigma2), k, pose,
                                     point + o.point_offset, r))
    return std::numeric_limits<double>::infinity();
  return r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
}

void check_observation(const Observation& o, const PinholeIntrinsics& k, const std::string& where) {
  if (!o.pixel.allFinite() || std::isinf(o.right_u))
    throw std::invalid_argument(where + ": observation has a non-finite pixel or right_u");
  if (!(o.inv_sigma2 > 0) || !std::isfinite(o.inv_sigma2))
    throw std::invalid_argument(where + ": inv_sigma2 = " + std::to_string(o.inv_sigma2) + " must be > 0");
  if (is_stereo(o) && !(k.bf > 0))
    throw std::invalid_argument(where + ": stereo observation (right_u = " + std::to_string(o.right_u) +
                                ") but intrinsics.bf = " + std::to_string(k.bf) + " is not > 0");
}

void check_intrinsics(const PinholeIntrinsics& k, const char* where) {
  if (!(k.fx > 0) || !(k.fy > 0) || !std::isfinite(k.cx) || !std::isfinite(k.cy) || !std::isfinite(k.bf))
    throw std::invalid_argument(std::string(where) + ": intrinsics need fx, fy > 0 and finite cx, cy, bf (fx = " +
                                std::to_string(k.fx) + ", fy = " + std::to_string(k.fy) + ")");
}

ceres::CostFunction* camera_point_cost(const Observation& o, const PinholeIntrinsics& k) {
  return new ReprojectionCost(o, k);
}

ceres::CostFunction* pose_only_cost(const Observation& o, const PinholeIntrinsics& k, const Eigen::Vector3d& p) {
  return new ReprojectionCost(o, k, &p);
}

ceres::Problem::Options borrowed_problem_options() {
  // Manifolds and losses live on the caller's stack; cost functions are owned.
  ceres::Problem::Options o;
  o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  // The blocks are ours and well formed: skip the per-residual duplicate and
  // size checks (a measurable share of building a 10k-residual problem).
  o.disable_all_safety_checks = true;
  return o;
}

bool sparse_available() {
  return ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ||
         ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE) ||
         ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::CX_SPARSE);
}

ceres::SparseLinearAlgebraLibraryType sparse_library() {
  if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) return ceres::SUITE_SPARSE;
  if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) return ceres::EIGEN_SPARSE;
  return ceres::CX_SPARSE;
}

void check_pose(const char* where, const Eigen::Isometry3d& T) {
  if (!T.matrix().allFinite()) throw std::invalid_argument(std::string(where) + ": pose is not finite");
  const double orthogonality = (T.rotation().transpose() * T.rotation() - Eigen::Matrix3d::Identity()).norm();
  if (!(orthogonality < 1e-6))
    throw std::invalid_argument(std::string(where) + ": pose rotation is not orthonormal (|R^T R - I| = " +
                                std::to_string(orthogonality) + ")");
}

}  // namespace

std::string PoseOptimizationOptions::validate() const {
  std::ostringstream m;
  if (rounds < 1)
    m << "rounds = " << rounds << " must be >= 1";
  else if (iterations_per_round < 1)
    m << "iterations_per_round = " << iterations_per_round << " must be >= 1";
  else if (!(chi2_mono > 0))
    m << "chi2_mono = " << chi2_mono << " must be > 0";
  else if (!(chi2_stereo > 0))
    m << "chi2_stereo = " << chi2_stereo << " must be > 0";
  return m.str();
}

std::string BundleAdjustmentOptions::validate() const {
  std::ostringstream m;
  if (max_iterations < 1)
    m << "max_iterations = " << max_iterations << " must be >= 1";
  else if (first_pass_iterations < 1)
    m << "first_pass_iterations = " << first_pass_iterations << " must be >= 1";
  else if (!(huber_mono > 0))
    m << "huber_mono = " << huber_mono << " must be > 0";
  else if (!(huber_stereo > 0))
    m << "huber_stereo = " << huber_stereo << " must be > 0";
  else if (num_threads < 1)
    m << "num_threads = " << num_threads << " must be >= 1";
  else if (!(chi2_mono > 0))
    m << "chi2_mono = " << chi2_mono << " must be > 0";
  else if (!(chi2_stereo > 0))
    m << "chi2_stereo = " << chi2_stereo << " must be > 0";
  return m.str();
}

PoseOptimizationResult optimize_pose(const Eigen::Isometry3d& T_camera_world_init,
                                     const std::vector<Eigen::Vector3d>& points_w,
                                     const std::vector<Observation>& observations, const PinholeIntrinsics& intrinsics,
                                     const PoseOptimizationOptions& options) {
  if (const std::string problem = options.validate(); !problem.empty())
    throw std::invalid_argument("PoseOptimizationOptions: " + problem);
  check_intrinsics(intrinsics, "optimize_pose");
  check_pose("optimize_pose", T_camera_world_init);
  const std::size_t n = observations.size();
  if (points_w.size() != n)
    throw std::invalid_argument("optimize_pose: " + std::to_string(points_w.size()) + " points for " +
                                std::to_string(n) + " observations");
  for (std::size_t i = 0; i < n; ++i) {
    check_observation(observations[i], intrinsics, "optimize_pose: observation " + std::to_string(i));
    if (!points_w[i].allFinite())
      throw std::invalid_argument("optimize_pose: point " + std::to_string(i) + " is not finite");
  }

  double initial[7], pose[7];
  detail::pose_to_block(T_camera_world_init.rotation(), T_camera_world_init.translation(), initial);
  std::copy(initial, initial + 7, pose);
  const auto bound = [&](std::size_t i) {
    return is_stereo(observations[i]) ? options.chi2_stereo : options.chi2_mono;
  };
  const auto classify = [&](const double* at, std::vector<bool>* inliers) {
    int count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const bool inlier = chi2(observations[i], intrinsics, at, points_w[i]) <= bound(i);
      (*inliers)[i] = inlier;
      count += inlier;
    }
    return count;
  };

  PoseOptimizationResult result;
  result.T_camera_world = T_camera_world_init;
  result.inliers.assign(n, false);
  // First round: everything in front of the camera, as ORB-SLAM starts with
  // every match an inlier.
  std::vector<bool> active(n, false);
  int num_active = 0;
  for (std::size_t i = 0; i < n; ++i) {
    active[i] = (detail::transform_point(initial, points_w[i])).z() > 0;
    num_active += active[i];
  }
  if (num_active < 3) {
    result.num_inliers = classify(initial, &result.inliers);
    return result;
  }

  PoseManifold manifold;
  ceres::HuberLoss huber_mono(std::sqrt(options.chi2_mono)), huber_stereo(std::sqrt(options.chi2_stereo));
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = options.iterations_per_round;
  solver_options.logging_type = ceres::SILENT;
  solver_options.num_threads = 1;
  for (int round = 0; round < options.rounds; ++round) {
    // Each round restarts from the initial pose with the current inlier set,
    // so one bad round cannot drag the next ones away (as ORB-SLAM does).
    std::copy(initial, initial + 7, pose);
    ceres::Problem problem(borrowed_problem_options());
    const bool robust = round + 1 < options.rounds || options.rounds == 1;
    for (std::size_t i = 0; i < n; ++i) {
      if (!active[i]) continue;
      ceres::LossFunction* loss = nullptr;
      if (robust) loss = is_stereo(observations[i]) ? &huber_stereo : &huber_mono;
      problem.AddResidualBlock(pose_only_cost(observations[i], intrinsics, points_w[i]), loss, pose);
    }
    problem.SetManifold(pose, &manifold);
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &problem, &summary);
    if (!summary.IsSolutionUsable()) {
      std::copy(initial, initial + 7, pose);
      break;
    }
    std::vector<bool> inliers(n, false);
    num_active = classify(pose, &inliers);
    active = inliers;
    if (num_active < kMinPoseRoundObservations) break;
  }
  result.num_inliers = classify(pose, &result.inliers);
  result.T_camera_world.linear() = detail::block_rotation(pose).toRotationMatrix();
  result.T_camera_world.translation() = detail::block_translation(pose);
  return result;
}

int BundleAdjustment::add_camera(const Eigen::Isometry3d& T_camera_world, bool fixed) {
  check_pose("BundleAdjustment::add_camera", T_camera_world);
  CameraBlock block{};
  detail::pose_to_block(T_camera_world.rotation(), T_camera_world.translation(), block.pose);
  block.fixed = fixed;
  cameras_.push_back(block);
  return static_cast<int>(cameras_.size()) - 1;
}

int BundleAdjustment::add_point(const Eigen::Vector3d& p_w, bool fixed) {
  if (!p_w.allFinite()) throw std::invalid_argument("BundleAdjustment::add_point: point is not finite");
  points_.push_back({{p_w.x(), p_w.y(), p_w.z()}, fixed});
  return static_cast<int>(points_.size()) - 1;
}

void BundleAdjustment::add_observation(const Observation& observation) {
  if (observation.camera < 0 || static_cast<std::size_t>(observation.camera) >= cameras_.size())
    throw std::invalid_argument("BundleAdjustment::add_observation: camera " + std::to_string(observation.camera) +
                                " not added (" + std::to_string(cameras_.size()) + " cameras)");
  if (observation.point < 0 || static_cast<std::size_t>(observation.point) >= points_.size())
    throw std::invalid_argument("BundleAdjustment::add_observation: point " + std::to_string(observation.point) +
                                " not added (" + std::to_string(points_.size()) + " points)");
  check_observation(observation, intrinsics_, "BundleAdjustment::add_observation");
  observations_.push_back(observation);
}

Eigen::Isometry3d BundleAdjustment::camera(int index) const {
  const CameraBlock& c = cameras_.at(static_cast<std::size_t>(index));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = detail::block_rotation(c.pose).toRotationMatrix();
  T.translation() = detail::block_translation(c.pose);
  return T;
}

Eigen::Vector3d BundleAdjustment::point(int index) const {
  const PointBlock& p = points_.at(static_cast<std::size_t>(index));
  return {p.p[0], p.p[1], p.p[2]};
}

BundleAdjustmentReport BundleAdjustment::solve(const BundleAdjustmentOptions& options) {
  if (const std::string problem = options.validate(); !problem.empty())
    throw std::invalid_argument("BundleAdjustmentOptions: " + problem);
  check_intrinsics(intrinsics_, "BundleAdjustment");
  const std::size_t n = observations_.size();
  BundleAdjustmentReport report;
  report.outliers.assign(n, false);

  const auto observation_chi2 = [&](std::size_t i) {
    const Observation& o = observations_[i];
    const PointBlock& p = points_[static_cast<std::size_t>(o.point)];
    return chi2(o, intrinsics_, cameras_[static_cast<std::size_t>(o.camera)].pose,
                Eigen::Vector3d(p.p[0], p.p[1], p.p[2]));
  };
  const auto bound = [&](std::size_t i) {
    return is_stereo(observations_[i]) ? options.chi2_stereo : options.chi2_mono;
  };
  std::vector<bool> active(n, false);
  for (std::size_t i = 0; i < n; ++i) active[i] = std::isfinite(observation_chi2(i));  // in front of its camera

  PoseManifold manifold;
  ceres::HuberLoss huber_mono(options.huber_mono), huber_stereo(options.huber_stereo);
  const auto run_pass = [&](bool robust, int iterations, ceres::Solver::Summary* summary) {
    ceres::Problem problem(borrowed_problem_options());
    std::vector<bool> camera_used(cameras_.size(), false), point_used(points_.size(), false);
    for (std::size_t i = 0; i < n; ++i) {
      if (!active[i]) continue;
      const Observation& o = observations_[i];
      ceres::LossFunction* loss = nullptr;
      if (robust) loss = is_stereo(o) ? &huber_stereo : &huber_mono;
      problem.AddResidualBlock(camera_point_cost(o, intrinsics_), loss,
                               cameras_[static_cast<std::size_t>(o.camera)].pose,
                               points_[static_cast<std::size_t>(o.point)].p);
      camera_used[static_cast<std::size_t>(o.camera)] = true;
      point_used[static_cast<std::size_t>(o.point)] = true;
    }
    if (problem.NumResidualBlocks() == 0) {
      summary->termination_type = ceres::CONVERGENCE;
      return;
    }
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    int free_cameras = 0, free_points = 0;
    for (std::size_t c = 0; c < cameras_.size(); ++c) {
      if (!camera_used[c]) continue;
      problem.SetManifold(cameras_[c].pose, &manifold);
      if (cameras_[c].fixed) {
        problem.SetParameterBlockConstant(cameras_[c].pose);
      } else {
        ++free_cameras;
        ordering->AddElementToGroup(cameras_[c].pose, 1);
      }
    }
    for (std::size_t p = 0; p < points_.size(); ++p) {
      if (!point_used[p]) continue;
      if (points_[p].fixed) {
        problem.SetParameterBlockConstant(points_[p].p);
      } else {
        ++free_points;
        ordering->AddElementToGroup(points_[p].p, 0);  // eliminated first (Schur complement)
      }
    }
    ceres::Solver::Options solver_options;
    solver_options.max_num_iterations = iterations;
    solver_options.num_threads = options.num_threads;
    solver_options.logging_type = ceres::SILENT;
    if (free_cameras > 0 && free_points > 0) {
      solver_options.linear_solver_type =
          free_cameras <= kMaxDenseSchurCameras || !sparse_available() ? ceres::DENSE_SCHUR : ceres::SPARSE_SCHUR;
      solver_options.linear_solver_ordering = ordering;
    } else if (sparse_available()) {
      solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;  // block-diagonal: points or cameras alone
    } else {
      solver_options.linear_solver_type = ceres::DENSE_QR;
    }
    if (solver_options.linear_solver_type != ceres::DENSE_SCHUR && solver_options.linear_solver_type != ceres::DENSE_QR)
      solver_options.sparse_linear_algebra_library_type = sparse_library();
    ceres::Solve(solver_options, &problem, summary);
  };
  const auto classify = [&]() {
    int outliers = 0;
    for (std::size_t i = 0; i < n; ++i) {
      report.outliers[i] = !(observation_chi2(i) <= bound(i));
      outliers += report.outliers[i];
    }
    return outliers;
  };

  std::ostringstream text;
  ceres::Solver::Summary first;
  run_pass(true, options.remove_outliers_and_refine ? options.first_pass_iterations : options.max_iterations, &first);
  text << "pass 1: " << first.BriefReport();
  report.initial_cost = first.initial_cost;
  report.final_cost = first.final_cost;
  report.iterations = static_cast<int>(first.iterations.size());
  report.usable = first.IsSolutionUsable();
  report.converged = first.termination_type == ceres::CONVERGENCE;
  report.num_outliers = classify();
  if (options.remove_outliers_and_refine && report.usable) {
    for (std::size_t i = 0; i < n; ++i) active[i] = active[i] && !report.outliers[i];
    ceres::Solver::Summary second;
    run_pass(false, options.max_iterations, &second);
    text << "; pass 2 without " << report.num_outliers << " outliers: " << second.BriefReport();
    report.final_cost = second.final_cost;
    report.iterations += static_cast<int>(second.iterations.size());
    report.usable = second.IsSolutionUsable();
    report.converged = second.termination_type == ceres::CONVERGENCE;
    report.num_outliers = classify();
  }
  report.summary = text.str();
  return report;
}

}  // namespace mspipe::slam
