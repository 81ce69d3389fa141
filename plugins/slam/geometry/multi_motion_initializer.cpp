#include "geometry/multi_motion_initializer.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace mspipe::slam {

namespace {

double deg(double radians) { return radians * 180.0 / EIGEN_PI; }

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

// Sampson distance (px^2) of a match under F: the first-order geometric error.
double sampson(const Eigen::Matrix3d& F, const cv::Point2f& a, const cv::Point2f& b) {
  const Eigen::Vector3d x1(a.x, a.y, 1), x2(b.x, b.y, 1);
  const Eigen::Vector3d Fx1 = F * x1, Ftx2 = F.transpose() * x2;
  const double num = x2.dot(Fx1);
  const double den = Fx1.x() * Fx1.x() + Fx1.y() * Fx1.y() + Ftx2.x() * Ftx2.x() + Ftx2.y() * Ftx2.y();
  return den > 0 ? num * num / den : 0.0;
}

double hull_coverage(const std::vector<cv::Point2f>& points, const cv::Size& image) {
  if (points.size() < 3 || image.area() <= 0) return 0.0;
  std::vector<cv::Point2f> hull;
  cv::convexHull(points, hull);
  return cv::contourArea(hull) / static_cast<double>(image.area());
}

}  // namespace

std::string MultiMotionOptions::validate() const {
  if (std::string e = two_view.validate(); !e.empty()) return "two_view." + e;
  if (max_motions < 1) return "max_motions = " + std::to_string(max_motions) + " is below the minimum 1";
  if (!(min_motion_fraction > 0 && min_motion_fraction < 1))
    return "min_motion_fraction = " + std::to_string(min_motion_fraction) + " is outside (0, 1)";
  if (!(max_kinematic_rotation_deg > 0))
    return "max_kinematic_rotation_deg = " + std::to_string(max_kinematic_rotation_deg) + " must be greater than 0";
  if (!(min_view_coverage >= 0 && min_view_coverage <= 1))
    return "min_view_coverage = " + std::to_string(min_view_coverage) + " is outside [0, 1]";
  return {};
}

MultiMotionResult initialize_two_view_multi_motion(const std::vector<cv::Point2f>& x1,
                                                   const std::vector<cv::Point2f>& x2, const Eigen::Matrix3d& K,
                                                   const cv::Size& image_size, const MultiMotionOptions& options,
                                                   const std::optional<Eigen::Isometry3d>& T_2_1_kinematic) {
  MultiMotionResult out;
  const int n = static_cast<int>(std::min(x1.size(), x2.size()));
  const Eigen::Matrix3d K_inv = K.inverse();
  const double inlier_px2 = 3.84 * options.two_view.sigma_px * options.two_view.sigma_px;  // chi2(1 dof, 95 %)
  std::vector<int> remaining(static_cast<std::size_t>(n));
  std::iota(remaining.begin(), remaining.end(), 0);

  for (int k = 0; k < options.max_motions; ++k) {
    const auto left = static_cast<int>(remaining.size());
    if (k > 0 && (left < options.two_view.min_triangulated || left < options.min_motion_fraction * n)) break;
    std::vector<cv::Point2f> a, b;
    a.reserve(remaining.size());
    b.reserve(remaining.size());
    for (int i : remaining) {
      a.push_back(x1[static_cast<std::size_t>(i)]);
      b.push_back(x2[static_cast<std::size_t>(i)]);
    }
    TwoViewOptions two_view = options.two_view;
    two_view.seed = options.two_view.seed + static_cast<std::uint64_t>(k) * 7919u;
    TwoViewResult r = initialize_two_view(a, b, K, two_view);
    // Which of a, b the result is over (all of them, or the consensus below).
    std::vector<std::size_t> subset(a.size());
    std::iota(subset.begin(), subset.end(), std::size_t{0});
    if (!r.success && options.max_motions > 1 && a.size() >= 8) {
      // Two motions of similar weight mislead the H/F model choice and its
      // reconstruction (the inliers of a fundamental matrix mix both). The
      // largest consensus of one fundamental matrix, alone, is one motion.
      std::vector<std::uint8_t> mask;
      // (OpenCV's RANSAC here seeds its own generator: deterministic.)
      const cv::Mat F = cv::findFundamentalMat(a, b, cv::FM_RANSAC, 1.5 * options.two_view.sigma_px, 0.999, mask);
      std::vector<cv::Point2f> ca, cb;
      std::vector<std::size_t> consensus;
      for (std::size_t j = 0; !F.empty() && j < mask.size(); ++j)
        if (mask[j]) {
          ca.push_back(a[j]);
          cb.push_back(b[j]);
          consensus.push_back(j);
        }
      // Only when what the consensus leaves holds a second motion of its own:
      // else the plain initialiser's refusal (too little parallax, a poor
      // reconstruction) stands, as it would without other motions.
      std::vector<cv::Point2f> ra, rb;
      for (std::size_t j = 0; j < mask.size(); ++j)
        if (!mask[j]) {
          ra.push_back(a[j]);
          rb.push_back(b[j]);
        }
      bool second_motion = false;
      if (static_cast<int>(ra.size()) >= options.two_view.min_triangulated &&
          static_cast<double>(ra.size()) >= options.min_motion_fraction * n) {
        std::vector<std::uint8_t> rest_mask;
        const cv::Mat F2 =
            cv::findFundamentalMat(ra, rb, cv::FM_RANSAC, 1.5 * options.two_view.sigma_px, 0.999, rest_mask);
        second_motion = !F2.empty() && std::count(rest_mask.begin(), rest_mask.end(), std::uint8_t{1}) >=
                                           options.two_view.min_triangulated;
      }
      if (second_motion && static_cast<int>(consensus.size()) >= options.two_view.min_triangulated &&
          consensus.size() < a.size()) {
        TwoViewResult again = initialize_two_view(ca, cb, K, two_view);
        if (again.success) {
          r = std::move(again);
          subset = std::move(consensus);
        }
      }
    }
    if (!r.success) {
      if (k == 0) {
        out.reason = r.reason;
        return out;
      }
      break;  // what is left is not one more rigid motion with enough parallax
    }
    MotionHypothesis h;
    std::vector<cv::Point2f> inlier_px;
    std::vector<std::uint8_t> explained(a.size(), 0);
    for (std::size_t q = 0; q < subset.size(); ++q)
      if (r.triangulated[q]) {
        h.inliers.push_back(remaining[subset[q]]);
        inlier_px.push_back(b[subset[q]]);
        explained[subset[q]] = 1;
      }
    h.view_coverage = hull_coverage(inlier_px, image_size);
    if (T_2_1_kinematic) {
      h.kinematic_rotation_deg =
          deg(Eigen::AngleAxisd(r.T_2_1.rotation().transpose() * T_2_1_kinematic->rotation()).angle());
      const Eigen::Vector3d t_kin = T_2_1_kinematic->translation();
      if (t_kin.norm() > 1e-9)
        h.kinematic_direction_deg =
            deg(std::acos(std::clamp(t_kin.normalized().dot(r.T_2_1.translation().normalized()), -1.0, 1.0)));
    }
    // Every remaining match this motion explains leaves with it (also those
    // it could not triangulate), so the next search sees only other motions.
    const Eigen::Matrix3d F = K_inv.transpose() * skew(r.T_2_1.translation()) * r.T_2_1.rotation() * K_inv;
    std::vector<int> rest;
    for (std::size_t j = 0; j < remaining.size(); ++j)
      if (!explained[j] && sampson(F, a[j], b[j]) > inlier_px2) rest.push_back(remaining[j]);
    h.two_view = std::move(r);
    out.motions.push_back(std::move(h));
    remaining = std::move(rest);
  }

  // Choose the camera's motion relative to the tissue.
  int best = 0;
  const auto& m = out.motions;
  if (T_2_1_kinematic) {
    // Also with one motion: a map on the only motion found, when it is not the
    // arm's, is a map of a moving object.
    for (std::size_t i = 1; i < m.size(); ++i)
      if (m[i].kinematic_rotation_deg < m[static_cast<std::size_t>(best)].kinematic_rotation_deg)
        best = static_cast<int>(i);
    const MotionHypothesis& c = m[static_cast<std::size_t>(best)];
    if (c.kinematic_rotation_deg > options.max_kinematic_rotation_deg) {
      out.reason = std::to_string(m.size()) + " motion(s) between the views and none agrees with the arm's (best: " +
                   std::to_string(c.kinematic_rotation_deg) + " deg of rotation apart)";
      return out;
    }
  } else if (m.size() > 1) {
    {
      for (std::size_t i = 1; i < m.size(); ++i)
        if (m[i].view_coverage > m[static_cast<std::size_t>(best)].view_coverage) best = static_cast<int>(i);
      const MotionHypothesis& c = m[static_cast<std::size_t>(best)];
      if (c.view_coverage < options.min_view_coverage) {
        out.reason = std::to_string(m.size()) + " motions between the views and none spreads over the view (best " +
                     std::to_string(c.view_coverage) + " of it): the inliers sit on moving objects";
        return out;
      }
    }
  }
  out.chosen_index = best;
  const MotionHypothesis& c = m[static_cast<std::size_t>(best)];
  // The chosen motion over every input match.
  out.chosen = c.two_view;
  out.chosen.points.assign(static_cast<std::size_t>(n), Eigen::Vector3d::Zero());
  out.chosen.triangulated.assign(static_cast<std::size_t>(n), false);
  // c.two_view's entries are over its own input subset, in the order its inliers were collected.
  std::size_t next = 0;
  for (std::size_t q = 0; q < c.two_view.triangulated.size(); ++q)
    if (c.two_view.triangulated[q]) {
      const auto i = static_cast<std::size_t>(c.inliers[next++]);
      out.chosen.points[i] = c.two_view.points[q];
      out.chosen.triangulated[i] = true;
    }
  out.success = true;
  return out;
}

}  // namespace mspipe::slam
