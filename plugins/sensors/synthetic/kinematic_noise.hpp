// Kinematic noise that is not white: a robot arm's camera pose is off by a
// bias that drifts slowly (joint offsets, cable stretch, warming) plus
// per-frame jitter. The covariance published with the pose is a nominal value
// (what a datasheet would state), never the generator's own noise.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

namespace mspipe::synthetic {

struct KinematicBiasOptions {
  bool enabled = true;                        ///< false: white noise only, covariance = its true variance (ideal)
  double translation_std_m = 0.002;           ///< stationary std of the bias per axis
  double rotation_std_deg = 0.3;              ///< per axis (rotation vector)
  double time_constant_s = 20.0;              ///< correlation time of the drift (Ornstein-Uhlenbeck)
  double nominal_translation_std_m = 0.0025;  ///< published per-axis std (the covariance's translation part)
  double nominal_rotation_std_deg = 0.35;     ///< published per-axis std (rotation part)
};

/// The drifting bias b(t) (rotation vector in rad, then translation in m): an
/// Ornstein-Uhlenbeck process sampled on knots 0.5 s apart and linearly
/// interpolated, computed from the knot 0 on so that any frame can be
/// rendered alone and in any order.
class KinematicBias {
 public:
  KinematicBias(const KinematicBiasOptions& options, std::uint64_t seed);
  Eigen::Matrix<double, 6, 1> at(double t) const;
  /// The published 6x6 covariance (rotation then translation): diagonal, nominal.
  Eigen::Matrix<double, 6, 6> nominal_covariance() const;
  /// Applies the bias of time t to a pose (rotation on the right, translation in the world, as the white noise).
  Eigen::Isometry3d apply(const Eigen::Isometry3d& pose, double t) const;

  static constexpr double kKnotSpacingS = 0.5;

 private:
  KinematicBiasOptions options_;
  std::uint64_t seed_;
};

}  // namespace mspipe::synthetic
