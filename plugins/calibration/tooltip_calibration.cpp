#include "tooltip_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/SVD>

namespace mspipe::calibration {
namespace {

// Least-squares plane through `points` (centroid and smallest singular vector).
void refine(const std::vector<Eigen::Vector3d>& points, Eigen::Vector3d& normal, double& distance) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : points) c += p;
  c /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - c) * (p - c).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU);
  normal = svd.matrixU().col(2);
  distance = normal.dot(c);
}

}  // namespace

PlaneFit fit_plane_ransac(const std::vector<Eigen::Vector3d>& points, const RansacOptions& o) {
  if (points.size() < 3)
    throw std::invalid_argument("plane fit: " + std::to_string(points.size()) + " point(s); at least 3 are needed");
  std::mt19937_64 rng(o.seed);
  std::uniform_int_distribution<std::size_t> pick(0, points.size() - 1);
  std::size_t best = 0;
  Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ();
  double best_d = 0;
  for (int it = 0; it < o.iterations; ++it) {
    const auto& a = points[pick(rng)];
    const auto& b = points[pick(rng)];
    const auto& c = points[pick(rng)];
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-12) continue;
    n.normalize();
    const double d = n.dot(a);
    std::size_t count = 0;
    for (const auto& p : points) count += std::abs(n.dot(p) - d) < o.threshold;
    if (count > best) best = count, best_n = n, best_d = d;
  }
  if (best < 3) throw std::invalid_argument("plane fit: no plane with at least 3 inliers (degenerate points?)");
  PlaneFit fit;
  for (int pass = 0; pass < 2; ++pass) {  // refine on the inliers, then once more on the refined inliers
    std::vector<Eigen::Vector3d> inliers;
    for (const auto& p : points)
      if (std::abs(best_n.dot(p) - best_d) < o.threshold) inliers.push_back(p);
    if (inliers.size() < 3) break;
    refine(inliers, best_n, best_d);
  }
  if (best_n.z() < 0) best_n = -best_n, best_d = -best_d;
  double sum = 0;
  fit.inliers = 0;
  for (const auto& p : points) {
    const double e = std::abs(best_n.dot(p) - best_d);
    if (e >= o.threshold) continue;
    ++fit.inliers;
    sum += e * e;
    fit.max_abs = std::max(fit.max_abs, e);
  }
  fit.normal = best_n;
  fit.distance = std::abs(best_d);
  fit.rms = fit.inliers ? std::sqrt(sum / static_cast<double>(fit.inliers)) : 0.0;
  return fit;
}

TooltipCalibration calibrate_tooltip(const std::vector<PlaneView>& views, const RansacOptions& options) {
  if (views.size() < 2)
    throw std::invalid_argument("tool tip: " + std::to_string(views.size()) +
                                " view(s); at least 2 at different known distances are needed");
  TooltipCalibration r;
  double sum_offset = 0, sum_rho = 0, sum_theta = 0;
  Eigen::Vector3d sum_axis = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < views.size(); ++i) {
    TooltipView v;
    v.true_distance = views[i].true_distance;
    try {
      v.plane = fit_plane_ransac(views[i].points, options);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("tool tip, view " + std::to_string(i) + " (at " + std::to_string(v.true_distance) +
                                  "): " + e.what());
    }
    v.measured_distance = v.plane.distance;
    v.rho = std::atan2(v.plane.normal.y(), v.plane.normal.z());
    v.theta = std::atan2(v.plane.normal.x(), v.plane.normal.z());
    sum_offset += v.measured_distance - v.true_distance;
    sum_rho += v.rho;
    sum_theta += v.theta;
    sum_axis += v.plane.normal;
    r.views.push_back(v);
  }
  const double n = static_cast<double>(views.size());
  r.offset = sum_offset / n;
  r.rho = sum_rho / n;
  r.theta = sum_theta / n;
  // First-order fit measured = slope * true + intercept.
  double mx = 0, my = 0;
  for (const auto& v : r.views) mx += v.true_distance, my += v.measured_distance;
  mx /= n, my /= n;
  double sxx = 0, sxy = 0;
  for (const auto& v : r.views) {
    sxx += (v.true_distance - mx) * (v.true_distance - mx);
    sxy += (v.true_distance - mx) * (v.measured_distance - my);
  }
  if (!(sxx > 1e-12))
    throw std::invalid_argument("tool tip: every view is at the same known distance; the first-order fit needs two");
  r.slope = sxy / sxx;
  r.intercept = my - r.slope * mx;
  double sum_fit = 0;
  for (const auto& v : r.views) {
    const double e = v.measured_distance - (r.slope * v.true_distance + r.intercept);
    sum_fit += e * e;
  }
  r.fit_rms = std::sqrt(sum_fit / n);
  r.axis = sum_axis.normalized();
  const Eigen::Vector3d z = r.axis;
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - z * z.x();
  x.normalize();
  r.T_tof_tip.linear().col(0) = x;
  r.T_tof_tip.linear().col(1) = z.cross(x);
  r.T_tof_tip.linear().col(2) = z;
  r.T_tof_tip.translation() = r.offset * r.axis;
  return r;
}

}  // namespace mspipe::calibration
