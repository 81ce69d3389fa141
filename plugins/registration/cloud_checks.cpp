// Cloud checks (see cloud_checks.hpp).
#include "cloud_checks.hpp"

#include <cmath>
#include <sstream>

#include <Eigen/Eigenvalues>

namespace mspipe::registration {

std::optional<std::string> registration_degeneracy(const PointCloud& cloud) {
  const std::size_t total = cloud.points ? cloud.points->size() : 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (std::size_t i = 0; i < total; ++i) {
    const auto p = (*cloud.points)[i].getVector3fMap().cast<double>();
    if (!p.allFinite()) continue;
    mean += p;
    ++n;
  }
  if (n < kMinRegistrationPoints) {
    std::ostringstream ss;
    ss << "only " << n << " finite point" << (n == 1 ? "" : "s")
       << (total != n ? " (of " + std::to_string(total) + ")" : "") << ", at least " << kMinRegistrationPoints
       << " are needed";
    return ss.str();
  }
  mean /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < total; ++i) {
    const auto p = (*cloud.points)[i].getVector3fMap().cast<double>();
    if (p.allFinite()) cov += (p - mean) * (p - mean).transpose();
  }
  cov /= static_cast<double>(n);
  // Ascending eigenvalues: spreads along the three principal axes.
  const Eigen::Vector3d spread =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvalues().cwiseMax(0).cwiseSqrt();
  const double scale = std::max(1.0, mean.norm());
  // float coordinates: spreads below ~1e-6 of the coordinates' size are rounding.
  if (spread[2] <= 1e-6 * scale)
    return "all " + std::to_string(n) + " points are at one place (" + std::to_string(mean.x()) + ", " +
           std::to_string(mean.y()) + ", " + std::to_string(mean.z()) + " " + cloud.unit + ")";
  if (spread[1] <= 1e-3 * spread[2])
    return "all " + std::to_string(n) + " points lie on one line: a rotation about it is not constrained";
  return std::nullopt;
}

double finite_extent(const std::vector<Eigen::Vector3f>& points) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(INFINITY), hi = Eigen::Vector3f::Constant(-INFINITY);
  bool any = false;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    any = true;
  }
  return any ? static_cast<double>((hi - lo).norm()) : 0.0;
}

double finite_extent(const PointCloud& cloud) {
  std::vector<Eigen::Vector3f> p;
  if (cloud.points) {
    p.reserve(cloud.points->size());
    for (const auto& q : cloud.points->points) p.emplace_back(q.x, q.y, q.z);
  }
  return finite_extent(p);
}

std::string implausible_extent_note(double extent, const std::string& unit) {
  const double metres = unit == "mm" ? extent * 1e-3 : extent;
  if (!(extent > 0) || (metres >= 1e-3 && metres <= 10)) return "";
  std::ostringstream ss;
  ss << "its extent is " << extent << " " << unit << ", implausible for a surgical model";
  if (unit == "m" && metres > 10 && metres * 1e-3 >= 1e-3)
    ss << ": the file is probably in mm (set its unit to mm)";
  else if (unit == "mm" && metres < 1e-3 && metres * 1e3 <= 10)
    ss << ": the file is probably in m (set its unit to m)";
  else if (metres > 10)
    ss << " (a file in mm read as m is 1000 times too large)";
  else
    ss << " (a file in m read as mm is 1000 times too small)";
  return ss.str();
}

}  // namespace mspipe::registration
