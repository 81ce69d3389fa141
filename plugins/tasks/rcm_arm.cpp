#include "rcm_arm.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace mspipe::tasks {

namespace {
constexpr double kDeg = M_PI / 180.0;

std::string format_number(int i, double v) {
  std::ostringstream s;
  s.precision(1);
  s << std::fixed << (i == 2 ? v * 1e3 : v / kDeg);
  return s.str();
}
const char* unit_of(int i) { return i == 2 ? " mm" : " deg"; }
std::string format_joint(int i, double v) { return format_number(i, v) + unit_of(i); }
}  // namespace

const char* joint_name(int i) {
  static const char* names[] = {"yaw", "pitch", "insertion", "roll"};
  return i >= 0 && i < 4 ? names[i] : "?";
}

std::string RcmArmLimits::validate() const {
  for (int i = 0; i < 4; ++i)
    if (!(lower[i] < upper[i]))
      return std::string(joint_name(i)) + " limits: lower " + format_joint(i, lower[i]) + " must be below upper " +
             format_joint(i, upper[i]);
  for (int i = 0; i < 2; ++i)
    if (lower[i] <= -89 * kDeg || upper[i] >= 89 * kDeg)
      return std::string(joint_name(i)) + " limits must lie within (-89, 89) deg, got [" + format_joint(i, lower[i]) +
             ", " + format_joint(i, upper[i]) + "]";
  if (!(lower[2] > 0))
    return "insertion lower limit must be > 0 mm (the tip beyond the RCM), got " + format_joint(2, lower[2]);
  return {};
}

RcmArm::RcmArm(RcmArmLimits limits) : limits_(limits) {}

Eigen::Isometry3d RcmArm::forward(const Joints& q) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(q[0], Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(q[1], Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(q[3], Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  T.translation() = q[2] * T.linear().col(2);
  return T;
}

Joints RcmArm::inverse_unchecked(const Eigen::Vector3d& tip, double roll) {
  // Shaft direction u = (cos p sin y, -sin p, cos p cos y).
  const double d = tip.norm();
  const double pitch = std::asin(std::clamp(-tip.y() / d, -1.0, 1.0));
  const double yaw = std::atan2(tip.x(), tip.z());
  return Joints(yaw, pitch, d, roll);
}

bool RcmArm::within_limits(const Joints& q, std::string* why) const {
  for (int i = 0; i < 4; ++i) {
    // A hair of slack: goals computed exactly on a limit must not flicker.
    const double eps = 1e-9;
    if (q[i] < limits_.lower[i] - eps || q[i] > limits_.upper[i] + eps) {
      if (why)
        *why = std::string(joint_name(i)) + " " + format_joint(i, q[i]) + " outside [" +
               format_number(i, limits_.lower[i]) + ", " + format_number(i, limits_.upper[i]) + "]" + unit_of(i);
      return false;
    }
  }
  return true;
}

std::optional<Joints> RcmArm::inverse(const Eigen::Vector3d& tip, double roll, std::string* why) const {
  if (tip.norm() < 1e-9) {
    if (why) *why = "the point is the RCM itself";
    return std::nullopt;
  }
  const Joints q = inverse_unchecked(tip, roll);
  if (!within_limits(q, why)) return std::nullopt;
  return q;
}

Joints RcmArm::clamp(const Joints& q) const { return q.cwiseMax(limits_.lower).cwiseMin(limits_.upper); }

}  // namespace mspipe::tasks
