#include "geometry/sim3.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Geometry>

#include "geometry/random_sampling.hpp"

namespace mspipe::slam {

Eigen::Isometry3d Sim3::to_isometry() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = t / s;
  return T;
}

std::string Sim3RansacOptions::validate() const {
  std::ostringstream m;
  if (iterations < 1)
    m << "iterations = " << iterations << " must be >= 1";
  else if (!(inlier_chi2 > 0))
    m << "inlier_chi2 = " << inlier_chi2 << " must be > 0";
  else if (min_inliers < 3)
    m << "min_inliers = " << min_inliers << " must be >= 3 (the minimal set)";
  return m.str();
}

namespace {

constexpr double kConfidence = 0.99;  // of drawing one all-inlier minimal set; bounds the iterations

Sim3 umeyama_fit(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst, bool fix_scale) {
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, !fix_scale);
  const Eigen::Matrix3d sR = T.topLeftCorner<3, 3>();
  Sim3 S;
  S.s = fix_scale ? 1.0 : std::cbrt(sR.determinant());
  S.R = sR / S.s;
  S.t = T.topRightCorner<3, 1>();
  return S;
}

}  // namespace

Sim3 estimate_sim3(const std::vector<Eigen::Vector3d>& p1, const std::vector<Eigen::Vector3d>& p2, bool fix_scale) {
  if (p1.size() != p2.size())
    throw std::invalid_argument("estimate_sim3: " + std::to_string(p1.size()) + " points in set 1 but " +
                                std::to_string(p2.size()) + " in set 2");
  if (p1.size() < 3)
    throw std::invalid_argument("estimate_sim3: " + std::to_string(p1.size()) + " point pairs, at least 3 needed");
  Eigen::Matrix3Xd src(3, static_cast<Eigen::Index>(p2.size())), dst(3, static_cast<Eigen::Index>(p1.size()));
  for (std::size_t i = 0; i < p1.size(); ++i) {
    src.col(static_cast<Eigen::Index>(i)) = p2[i];
    dst.col(static_cast<Eigen::Index>(i)) = p1[i];
  }
  if (!src.allFinite() || !dst.allFinite()) throw std::invalid_argument("estimate_sim3: non-finite point");
  return umeyama_fit(src, dst, fix_scale);
}

Sim3Result estimate_sim3_ransac(const std::vector<Eigen::Vector3d>& points_c1,
                                const std::vector<Eigen::Vector3d>& points_c2,
                                const std::vector<Eigen::Vector2d>& pixels_1,
                                const std::vector<Eigen::Vector2d>& pixels_2, const std::vector<double>& sigma2_1,
                                const std::vector<double>& sigma2_2, const Eigen::Matrix3d& K,
                                const Sim3RansacOptions& options) {
  if (const std::string problem = options.validate(); !problem.empty())
    throw std::invalid_argument("Sim3RansacOptions: " + problem);
  const std::size_t n = points_c1.size();
  const auto check_size = [n](std::size_t size, const char* name, bool may_be_empty) {
    if (size != n && !(may_be_empty && size == 0))
      throw std::invalid_argument(std::string("estimate_sim3_ransac: ") + name + " has " + std::to_string(size) +
                                  " entries for " + std::to_string(n) + " matches");
  };
  check_size(points_c2.size(), "points_c2", false);
  check_size(pixels_1.size(), "pixels_1", false);
  check_size(pixels_2.size(), "pixels_2", false);
  check_size(sigma2_1.size(), "sigma2_1", true);
  check_size(sigma2_2.size(), "sigma2_2", true);
  std::vector<double> bound1(n, options.inlier_chi2), bound2(n, options.inlier_chi2);
  for (std::size_t i = 0; i < n; ++i) {
    if (!points_c1[i].allFinite() || !points_c2[i].allFinite() || !pixels_1[i].allFinite() || !pixels_2[i].allFinite())
      throw std::invalid_argument("estimate_sim3_ransac: match " + std::to_string(i) + " is not finite");
    const double s1 = sigma2_1.empty() ? 1.0 : sigma2_1[i], s2 = sigma2_2.empty() ? 1.0 : sigma2_2[i];
    if (!(s1 > 0) || !(s2 > 0) || !std::isfinite(s1) || !std::isfinite(s2))
      throw std::invalid_argument("estimate_sim3_ransac: sigma2 of match " + std::to_string(i) + " must be > 0");
    bound1[i] *= s1;
    bound2[i] *= s2;
  }

  Sim3Result result;
  result.inliers.assign(n, false);
  if (n < static_cast<std::size_t>(std::max(3, options.min_inliers))) return result;

  // A match is an inlier when each point, mapped into the other camera,
  // projects onto the pixel observed there: a 3D distance test would be
  // dominated by the depth noise of far points.
  const auto classify = [&](const Sim3& S_1_2, std::vector<bool>* mask) {
    const Sim3 S_2_1 = S_1_2.inverse();
    int count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d in1 = S_1_2 * points_c2[i], in2 = S_2_1 * points_c1[i];
      const bool inlier = in1.z() > 0 && in2.z() > 0 &&
                          ((K * in1).hnormalized() - pixels_1[i]).squaredNorm() <= bound1[i] &&
                          ((K * in2).hnormalized() - pixels_2[i]).squaredNorm() <= bound2[i];
      (*mask)[i] = inlier;
      count += inlier;
    }
    return count;
  };
  const auto valid = [](const Sim3& S) { return std::isfinite(S.s) && S.s > 0 && S.R.allFinite() && S.t.allFinite(); };

  MinimalSetSampler sampler(options.seed);
  Sim3 best;
  int best_count = 0;
  std::vector<bool> best_mask(n, false), mask(n, false);
  Eigen::Matrix3Xd src(3, 3), dst(3, 3);
  int max_iterations = options.iterations;
  for (int it = 0; it < max_iterations; ++it) {
    const auto set = sampler.sample<3>(static_cast<int>(n));
    for (int k = 0; k < 3; ++k) {
      src.col(k) = points_c2[set[k]];
      dst.col(k) = points_c1[set[k]];
    }
    const Sim3 S = umeyama_fit(src, dst, options.fix_scale);
    if (!valid(S)) continue;
    const int count = classify(S, &mask);
    if (count > best_count) {
      best_count = count;
      best = S;
      best_mask.swap(mask);
      const double w = static_cast<double>(count) / static_cast<double>(n);
      const double all_inliers = w * w * w;
      if (all_inliers >= 1.0) break;
      const double needed = std::log(1.0 - kConfidence) / std::log(1.0 - all_inliers);
      if (needed < options.iterations) max_iterations = static_cast<int>(std::ceil(needed));  // also false for NaN
    }
  }
  if (best_count < 3) return result;

  // Closed form on all inliers, re-classified until the set settles.
  for (int round = 0; round < 4; ++round) {
    std::vector<Eigen::Vector3d> in1, in2;
    for (std::size_t i = 0; i < n; ++i)
      if (best_mask[i]) {
        in1.push_back(points_c1[i]);
        in2.push_back(points_c2[i]);
      }
    const Sim3 S = estimate_sim3(in1, in2, options.fix_scale);
    if (!valid(S)) break;
    const int count = classify(S, &mask);
    if (count < best_count) break;
    const bool settled = mask == best_mask;
    best_count = count;
    best = S;
    best_mask.swap(mask);
    if (settled) break;
  }
  result.S_1_2 = best;
  result.inliers = best_mask;
  result.num_inliers = best_count;
  result.success = best_count >= options.min_inliers;
  return result;
}

}  // namespace mspipe::slam
