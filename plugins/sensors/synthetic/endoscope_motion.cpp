#include "endoscope_motion.hpp"

#include <algorithm>

#include <cmath>

namespace mspipe::synthetic {
namespace {
constexpr double kDeg = M_PI / 180.0;
}

Eigen::Vector3d RcmMotion::shaft_direction(double t) const {
  const double w = 2.0 * M_PI / options_.period_s;
  const double pitch = (options_.tilt_deg + options_.pivot_amplitude_deg * std::sin(w * t) + reaim_deg(t)) * kDeg;
  const double yaw = options_.pivot_amplitude_deg * std::sin(w * 0.73 * t + 1.1) * kDeg;
  // Straight down, tilted towards +y by the pitch, then turned about the vertical by the yaw.
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
         Eigen::Vector3d(0, 0, -1);
}

double RcmMotion::withdrawal(double t) const {
  const double t0 = options_.withdrawal_start_s, t1 = options_.withdrawal_end_s;
  if (options_.withdrawal_m <= 0.0 || t < t0 || t >= t1) return 0.0;
  const double quarter = 0.25 * (t1 - t0);
  const double x = std::min({(t - t0) / quarter, (t1 - t) / quarter, 1.0});
  return options_.withdrawal_m * x * x * (3.0 - 2.0 * x);
}

double RcmMotion::reaim_deg(double t) const {
  const RcmMotionOptions& o = options_;
  if (o.reaim_deg <= 0.0 || t < o.reaim_start_s) return 0.0;
  const auto smoothstep = [](double x) {
    x = std::clamp(x, 0.0, 1.0);
    return x * x * (3.0 - 2.0 * x);
  };
  const double back_from = o.reaim_end_s + o.reaim_hold_s;
  if (t < o.reaim_end_s) return o.reaim_deg * smoothstep((t - o.reaim_start_s) / (o.reaim_end_s - o.reaim_start_s));
  if (t < back_from) return o.reaim_deg;
  return o.reaim_deg * (1.0 - smoothstep((t - back_from) / o.reaim_back_s));
}

double RcmMotion::insertion(double t) const {
  const double w = 2.0 * M_PI / options_.period_s;
  return options_.insertion_m + options_.insertion_amplitude_m * std::sin(w * 1.31 * t + 0.4) - withdrawal(t);
}

Eigen::Isometry3d RcmMotion::pose(double t) const {
  const Eigen::Vector3d z = shaft_direction(t);
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized();  // image x ~ world x
  const double w = 2.0 * M_PI / options_.period_s;
  const double roll = options_.roll_amplitude_deg * std::sin(w * 0.53 * t + 2.0) * kDeg;
  x = Eigen::AngleAxisd(roll, z) * x;
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = options_.rcm + insertion(t) * z;
  return T;
}

}  // namespace mspipe::synthetic
