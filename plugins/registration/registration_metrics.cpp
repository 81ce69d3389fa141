#include "registration_metrics.hpp"

#include <algorithm>
#include <cmath>

namespace mspipe::registration {

double rotation_error_deg(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& groundtruth) {
  const Eigen::Matrix3d dR = estimate.linear().transpose() * groundtruth.linear();
  const double c = std::clamp((dR.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

double translation_error(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& groundtruth) {
  return (estimate.translation() - groundtruth.translation()).norm();
}

double tre_rmse(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& groundtruth,
                const std::vector<Eigen::Vector3d>& points) {
  if (points.empty()) return 0.0;
  double sum = 0;
  for (const auto& p : points) sum += (estimate * p - groundtruth * p).squaredNorm();
  return std::sqrt(sum / static_cast<double>(points.size()));
}

}  // namespace mspipe::registration
