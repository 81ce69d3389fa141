#include "displacement.hpp"

#include <cmath>
#include <random>
#include <sstream>

#include "mspipe/error.hpp"

namespace mspipe::tasks {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string violation(const std::string& field, double value, const std::string& bound) {
  std::ostringstream s;
  s << "displacement: " << field << " = " << value << " violates " << bound;
  return s.str();
}

}  // namespace

std::string DisplacementOptions::validate() const {
  if (!(max_yaw_deg >= 0 && max_yaw_deg <= 180)) return violation("max_yaw_deg", max_yaw_deg, "[0, 180]");
  if (!(max_tilt_deg >= 0 && max_tilt_deg <= 90)) return violation("max_tilt_deg", max_tilt_deg, "[0, 90]");
  if (!(min_translation_m >= 0)) return violation("min_translation_m", min_translation_m, ">= 0");
  if (!(max_translation_m >= min_translation_m))
    return violation("max_translation_m", max_translation_m,
                     ">= min_translation_m (" + std::to_string(min_translation_m) + ")");
  if (!(up.norm() > 0)) return violation("up (norm)", up.norm(), "> 0");
  return {};
}

Eigen::Isometry3d seeded_displacement(const DisplacementOptions& o) {
  if (const std::string e = o.validate(); !e.empty()) throw ConfigError(e);
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Eigen::Vector3d up = o.up.normalized();
  // Every draw is made whatever the bounds, so one seed gives the same yaw
  // with or without a tilt.
  const double yaw = unit(rng) * o.max_yaw_deg * kPi / 180.0;
  const double tilt = unit(rng) * o.max_tilt_deg * kPi / 180.0;
  const double tilt_azimuth = (unit(rng) + 1.0) * kPi;
  // A uniform direction: normalised Gaussian triple.
  std::normal_distribution<double> gauss(0.0, 1.0);
  Eigen::Vector3d dir(gauss(rng), gauss(rng), gauss(rng));
  if (dir.norm() < 1e-12) dir = Eigen::Vector3d::UnitX();
  dir.normalize();
  const double length = o.min_translation_m + 0.5 * (unit(rng) + 1.0) * (o.max_translation_m - o.min_translation_m);

  // A horizontal axis at `tilt_azimuth` about up.
  const Eigen::Vector3d any = std::abs(up.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d h0 = up.cross(any).normalized();
  const Eigen::Vector3d axis = Eigen::AngleAxisd(tilt_azimuth, up) * h0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(tilt, axis) * Eigen::AngleAxisd(yaw, up)).toRotationMatrix();
  T.translation() = length * dir;
  return T;
}

TriangleMesh displace_mesh(const TriangleMesh& mesh, const Eigen::Isometry3d& T, const std::string& frame) {
  const double unit_per_m = mesh.unit == "mm" ? 1e3 : 1.0;
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = (T.translation() * unit_per_m).cast<float>();
  TriangleMesh out = mesh;
  for (auto& v : out.vertices) v = R * v + t;
  for (auto& n : out.normals) n = R * n;
  out.frame = frame;
  return out;
}

TriangleMesh mesh_in_unit(TriangleMesh mesh, const std::string& unit) {
  const double from = mesh.unit == "mm" ? 1e-3 : 1.0, to = unit == "mm" ? 1e-3 : 1.0;
  const auto k = static_cast<float>(from / to);
  if (k != 1.0f)
    for (auto& v : mesh.vertices) v *= k;
  mesh.unit = unit == "mm" ? "mm" : "m";
  return mesh;
}

}  // namespace mspipe::tasks
