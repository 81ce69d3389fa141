#include "geometry/pnp_solver.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "geometry/random_sampling.hpp"

namespace mspipe::slam {

std::string PnpOptions::validate() const {
  std::ostringstream m;
  if (iterations < 1)
    m << "iterations = " << iterations << " must be >= 1";
  else if (!(reprojection_px > 0))
    m << "reprojection_px = " << reprojection_px << " must be > 0";
  else if (min_inliers < 5)
    m << "min_inliers = " << min_inliers << " must be >= 5 (the minimal set)";
  else if (!(confidence > 0 && confidence < 1))
    m << "confidence = " << confidence << " must be in (0, 1)";
  return m.str();
}

namespace {

constexpr int kMinimalSet = 5;  // as OpenCV's own EPnP RANSAC: 4 points leave EPnP ill-conditioned

Eigen::Isometry3d to_isometry(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R_cv;
  cv::Rodrigues(rvec, R_cv);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  cv::cv2eigen(R_cv, R);
  cv::cv2eigen(tvec, t);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

void to_rvec_tvec(const Eigen::Isometry3d& T, cv::Mat* rvec, cv::Mat* tvec) {
  cv::Mat R_cv;
  cv::eigen2cv(Eigen::Matrix3d(T.rotation()), R_cv);
  cv::Rodrigues(R_cv, *rvec);
  cv::eigen2cv(Eigen::Vector3d(T.translation()), *tvec);
}

}  // namespace

PnpResult solve_pnp_ransac(const std::vector<Eigen::Vector3d>& points_w, const std::vector<Eigen::Vector2d>& pixels,
                           const Eigen::Matrix3d& K, const std::vector<double>& sigma2, const PnpOptions& options) {
  if (const std::string problem = options.validate(); !problem.empty())
    throw std::invalid_argument("PnpOptions: " + problem);
  const std::size_t n = points_w.size();
  if (pixels.size() != n)
    throw std::invalid_argument("solve_pnp_ransac: " + std::to_string(n) + " points but " +
                                std::to_string(pixels.size()) + " pixels");
  if (!sigma2.empty() && sigma2.size() != n)
    throw std::invalid_argument("solve_pnp_ransac: " + std::to_string(sigma2.size()) + " sigma2 values for " +
                                std::to_string(n) + " correspondences");
  std::vector<double> bound(n, options.reprojection_px);
  for (std::size_t i = 0; i < n; ++i) {
    if (!points_w[i].allFinite() || !pixels[i].allFinite())
      throw std::invalid_argument("solve_pnp_ransac: correspondence " + std::to_string(i) + " is not finite");
    if (!sigma2.empty()) {
      if (!(sigma2[i] > 0) || !std::isfinite(sigma2[i]))
        throw std::invalid_argument("solve_pnp_ransac: sigma2[" + std::to_string(i) +
                                    "] = " + std::to_string(sigma2[i]) + " must be > 0");
      bound[i] *= sigma2[i];
    }
  }

  PnpResult result;
  result.inliers.assign(n, false);
  if (n < static_cast<std::size_t>(std::max(kMinimalSet, options.min_inliers))) return result;

  std::vector<cv::Point3d> object(n);
  std::vector<cv::Point2d> image(n);
  for (std::size_t i = 0; i < n; ++i) {
    object[i] = {points_w[i].x(), points_w[i].y(), points_w[i].z()};
    image[i] = {pixels[i].x(), pixels[i].y()};
  }
  cv::Mat K_cv;
  cv::eigen2cv(K, K_cv);

  const auto classify = [&](const Eigen::Isometry3d& T, std::vector<bool>* mask) {
    int count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p = T * points_w[i];
      bool inlier = false;
      if (p.z() > 0) inlier = ((K * p).hnormalized() - pixels[i]).squaredNorm() <= bound[i];
      (*mask)[i] = inlier;
      count += inlier;
    }
    return count;
  };

  MinimalSetSampler sampler(options.seed);
  int best_count = 0;
  Eigen::Isometry3d best_T = Eigen::Isometry3d::Identity();
  std::vector<bool> best_mask(n, false), mask(n, false);
  std::vector<cv::Point3d> set_object(kMinimalSet);
  std::vector<cv::Point2d> set_image(kMinimalSet);
  int max_iterations = options.iterations;
  for (int it = 0; it < max_iterations; ++it) {
    const auto set = sampler.sample<kMinimalSet>(static_cast<int>(n));
    for (int k = 0; k < kMinimalSet; ++k) {
      set_object[k] = object[set[k]];
      set_image[k] = image[set[k]];
    }
    cv::Mat rvec, tvec;
    bool solved = false;
    try {
      solved = cv::solvePnP(set_object, set_image, K_cv, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_EPNP);
    } catch (const cv::Exception&) {
      solved = false;  // degenerate minimal set (e.g. collinear points)
    }
    if (!solved) continue;
    const Eigen::Isometry3d T = to_isometry(rvec, tvec);
    if (!T.matrix().allFinite()) continue;
    const int count = classify(T, &mask);
    if (count > best_count) {
      best_count = count;
      best_T = T;
      best_mask.swap(mask);
      // Iterations that give `confidence` of drawing one all-inlier set at this inlier ratio.
      const double w = static_cast<double>(count) / static_cast<double>(n);
      const double all_inliers = std::pow(w, kMinimalSet);
      if (all_inliers >= 1.0) break;
      const double needed = std::log(1.0 - options.confidence) / std::log(1.0 - all_inliers);
      if (needed < options.iterations) max_iterations = static_cast<int>(std::ceil(needed));  // also false for NaN
    }
  }
  if (best_count < kMinimalSet) return result;

  // Levenberg-Marquardt on the inliers, re-classifying until the set settles.
  for (int round = 0; round < 4; ++round) {
    std::vector<cv::Point3d> in_object;
    std::vector<cv::Point2d> in_image;
    for (std::size_t i = 0; i < n; ++i)
      if (best_mask[i]) {
        in_object.push_back(object[i]);
        in_image.push_back(image[i]);
      }
    cv::Mat rvec, tvec;
    to_rvec_tvec(best_T, &rvec, &tvec);
    try {
      if (!cv::solvePnP(in_object, in_image, K_cv, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE)) break;
    } catch (const cv::Exception&) {
      break;
    }
    const Eigen::Isometry3d T = to_isometry(rvec, tvec);
    if (!T.matrix().allFinite()) break;
    const int count = classify(T, &mask);
    if (count < best_count) break;
    const bool settled = mask == best_mask;
    best_count = count;
    best_T = T;
    best_mask.swap(mask);
    if (settled) break;
  }
  result.T_camera_world = best_T;
  result.inliers = best_mask;
  result.num_inliers = best_count;
  result.success = best_count >= options.min_inliers;
  return result;
}

}  // namespace mspipe::slam
