#include "place_recognition/sim3_refinement.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <ceres/ceres.h>

#include "geometry/ceres_pose.hpp"

namespace mspipe::slam {

std::string Sim3RefinementOptions::validate() const {
  std::ostringstream why;
  if (!(chi2 > 0) || !std::isfinite(chi2))
    why << "chi2 = " << chi2 << " must be > 0";
  else if (iterations < 1)
    why << "iterations = " << iterations << " must be >= 1";
  else if (min_inliers < 3)
    why << "min_inliers = " << min_inliers << " must be >= 3";
  return why.str();
}

namespace {

struct Intrinsics {
  double fx, fy, cx, cy;
};

// Whitened reprojection residual of a point already in the camera frame.
template <typename T>
bool reproject(const Eigen::Matrix<T, 3, 1>& P, const Intrinsics& k, const Eigen::Vector2d& pixel, double weight,
               T* r) {
  if (!(P.z() > T(0))) return false;
  const T inv_z = T(1) / P.z();
  r[0] = T(weight) * (T(k.fx) * P.x() * inv_z + T(k.cx) - T(pixel.x()));
  r[1] = T(weight) * (T(k.fy) * P.y() * inv_z + T(k.cy) - T(pixel.y()));
  return true;
}

/// Camera 2's point mapped by S_1_2 into image 1: s R X2 + t.
struct IntoImage1 {
  Eigen::Vector3d X2;
  Eigen::Vector2d pixel;
  double weight;
  Intrinsics k;
  template <typename T>
  bool operator()(const T* pose, const T* log_s, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(pose);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(pose + 4);
    const Eigen::Matrix<T, 3, 1> P = exp(log_s[0]) * (q * X2.cast<T>()) + t;
    return reproject(P, k, pixel, weight, r);
  }
};

/// Camera 1's point mapped by S_1_2^-1 into image 2: R^T (X1 - t) / s.
struct IntoImage2 {
  Eigen::Vector3d X1;
  Eigen::Vector2d pixel;
  double weight;
  Intrinsics k;
  template <typename T>
  bool operator()(const T* pose, const T* log_s, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(pose);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(pose + 4);
    const Eigen::Matrix<T, 3, 1> P = exp(-log_s[0]) * (q.conjugate() * (X1.cast<T>() - t));
    return reproject(P, k, pixel, weight, r);
  }
};

Sim3 block_to_sim3(const double* pose, double log_s) {
  return {std::exp(log_s), detail::block_rotation(pose).toRotationMatrix(), detail::block_translation(pose)};
}

// The larger of the two whitened squared errors of a match (infinity behind a camera).
double match_chi2(const Sim3& S_1_2, const Sim3Match& m, const Intrinsics& k) {
  const Sim3 S_2_1 = S_1_2.inverse();
  const Eigen::Vector3d P1 = S_1_2 * m.X2, P2 = S_2_1 * m.X1;
  double r1[2], r2[2];
  if (!reproject(P1, k, m.pixel1, std::sqrt(m.inv_sigma2_1), r1) ||
      !reproject(P2, k, m.pixel2, std::sqrt(m.inv_sigma2_2), r2))
    return std::numeric_limits<double>::infinity();
  return std::max(r1[0] * r1[0] + r1[1] * r1[1], r2[0] * r2[0] + r2[1] * r2[1]);
}

// The scale that best maps R X2 + t onto X1 over the inliers, relative errors
// (weights 1 / |X1|^2); the current one when undetermined.
double closed_form_scale(const Sim3& S, const std::vector<Sim3Match>& matches, const std::vector<bool>& inliers) {
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < matches.size(); ++i) {
    if (!inliers[i]) continue;
    const Eigen::Vector3d RX2 = S.R * matches[i].X2;
    const double w = 1.0 / std::max(matches[i].X1.squaredNorm(), 1e-12);
    num += w * (matches[i].X1 - S.t).dot(RX2);
    den += w * RX2.squaredNorm();
  }
  const double s = den > 0 ? num / den : S.s;
  return s > 0 && std::isfinite(s) ? s : S.s;
}

}  // namespace

Sim3RefinementResult refine_sim3(const Sim3& S_1_2_initial, const std::vector<Sim3Match>& matches,
                                 const Eigen::Matrix3d& K, const Sim3RefinementOptions& options) {
  if (const std::string e = options.validate(); !e.empty()) throw std::invalid_argument("Sim3RefinementOptions: " + e);
  if (!(S_1_2_initial.s > 0) || !S_1_2_initial.R.allFinite() || !S_1_2_initial.t.allFinite())
    throw std::invalid_argument("refine_sim3: the initial similarity is not valid (scale " +
                                std::to_string(S_1_2_initial.s) + ")");
  for (std::size_t i = 0; i < matches.size(); ++i) {
    const Sim3Match& m = matches[i];
    if (!m.X1.allFinite() || !m.X2.allFinite() || !m.pixel1.allFinite() || !m.pixel2.allFinite())
      throw std::invalid_argument("refine_sim3: match " + std::to_string(i) + " is not finite");
    if (!(m.inv_sigma2_1 > 0) || !(m.inv_sigma2_2 > 0))
      throw std::invalid_argument("refine_sim3: match " + std::to_string(i) + " has a non-positive weight");
  }
  const Intrinsics k{K(0, 0), K(1, 1), K(0, 2), K(1, 2)};

  double pose[7];
  detail::pose_to_block(S_1_2_initial.R, S_1_2_initial.t, pose);
  double log_s = std::log(S_1_2_initial.s);
  Sim3RefinementResult result;
  // Matches behind a camera at the start take no part; the others are
  // re-classified after each step (an outlier of a poor start can come back).
  std::vector<bool> usable(matches.size(), false);
  for (std::size_t i = 0; i < matches.size(); ++i) usable[i] = std::isfinite(match_chi2(S_1_2_initial, matches[i], k));
  result.inliers = usable;

  const auto solve = [&](int iterations) {
    ceres::Problem::Options problem_options;
    problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    detail::PoseManifold manifold;
    ceres::HuberLoss huber(std::sqrt(options.chi2));
    int used = 0;
    for (std::size_t i = 0; i < matches.size(); ++i) {
      if (!result.inliers[i]) continue;
      const Sim3Match& m = matches[i];
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<IntoImage1, 2, 7, 1>(
                                   new IntoImage1{m.X2, m.pixel1, std::sqrt(m.inv_sigma2_1), k}),
                               &huber, pose, &log_s);
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<IntoImage2, 2, 7, 1>(
                                   new IntoImage2{m.X1, m.pixel2, std::sqrt(m.inv_sigma2_2), k}),
                               &huber, pose, &log_s);
      ++used;
    }
    if (used == 0) return;
    problem.SetManifold(pose, &manifold);
    problem.SetParameterBlockConstant(&log_s);  // see the header: the scale comes from the points
    ceres::Solver::Options solver;
    solver.max_num_iterations = iterations;
    solver.linear_solver_type = ceres::DENSE_QR;
    solver.logging_type = ceres::SILENT;
    solver.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
  };
  // Returns the inlier count and how many of the previous inliers were dropped.
  const auto classify = [&] {
    const Sim3 S = block_to_sim3(pose, log_s);
    int inliers = 0, dropped = 0;
    for (std::size_t i = 0; i < matches.size(); ++i) {
      const bool in = usable[i] && match_chi2(S, matches[i], k) <= options.chi2;
      dropped += result.inliers[i] && !in;
      result.inliers[i] = in;
      inliers += in;
    }
    return std::make_pair(inliers, dropped);
  };
  const auto update_scale = [&] {
    if (options.fix_scale) return;
    log_s = std::log(closed_form_scale(block_to_sim3(pose, log_s), matches, result.inliers));
  };

  solve(options.iterations);
  classify();
  update_scale();
  const auto [first_inliers, dropped] = classify();
  result.S_1_2 = block_to_sim3(pose, log_s);
  if (first_inliers < options.min_inliers) {
    result.num_inliers = first_inliers;
    return result;
  }
  solve(dropped > 0 ? 2 * options.iterations : options.iterations);
  classify();
  update_scale();
  result.num_inliers = classify().first;
  result.S_1_2 = block_to_sim3(pose, log_s);
  result.success = result.num_inliers >= options.min_inliers;
  return result;
}

}  // namespace mspipe::slam
