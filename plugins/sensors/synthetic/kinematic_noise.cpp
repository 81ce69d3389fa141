#include "kinematic_noise.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace mspipe::synthetic {

KinematicBias::KinematicBias(const KinematicBiasOptions& options, std::uint64_t seed)
    : options_(options), seed_(seed * 0xA24BAED4963EE407ull + 0x9FB21C651E98DF25ull) {}

Eigen::Matrix<double, 6, 1> KinematicBias::at(double t) const {
  Eigen::Matrix<double, 6, 1> sigma;
  const double sr = options_.rotation_std_deg * M_PI / 180.0, st = options_.translation_std_m;
  sigma << sr, sr, sr, st, st, st;
  if (!options_.enabled || sigma.isZero()) return Eigen::Matrix<double, 6, 1>::Zero();
  const double u = std::max(0.0, t) / kKnotSpacingS;
  const auto j = static_cast<std::uint64_t>(std::floor(u));
  const double a = std::exp(-kKnotSpacingS / std::max(options_.time_constant_s, 1e-6));
  const double b = std::sqrt(std::max(0.0, 1.0 - a * a));
  // One sequential stream from knot 0: the same knots whatever frame asks.
  std::mt19937_64 rng(seed_);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Matrix<double, 6, 1> prev, next;
  for (int i = 0; i < 6; ++i) prev[i] = n(rng);
  for (std::uint64_t k = 0; k < j; ++k)
    for (int i = 0; i < 6; ++i) prev[i] = a * prev[i] + b * n(rng);
  for (int i = 0; i < 6; ++i) next[i] = a * prev[i] + b * n(rng);
  const double f = u - static_cast<double>(j);
  return ((1.0 - f) * prev + f * next).cwiseProduct(sigma);
}

Eigen::Matrix<double, 6, 6> KinematicBias::nominal_covariance() const {
  const double sr = options_.nominal_rotation_std_deg * M_PI / 180.0, st = options_.nominal_translation_std_m;
  Eigen::Matrix<double, 6, 6> c = Eigen::Matrix<double, 6, 6>::Zero();
  c.diagonal() << sr * sr, sr * sr, sr * sr, st * st, st * st, st * st;
  return c;
}

Eigen::Isometry3d KinematicBias::apply(const Eigen::Isometry3d& pose, double t) const {
  const Eigen::Matrix<double, 6, 1> b = at(t);
  Eigen::Isometry3d out = pose;
  const Eigen::Vector3d rot = b.head<3>();
  if (rot.norm() > 0) out.linear() = pose.linear() * Eigen::AngleAxisd(rot.norm(), rot.normalized()).toRotationMatrix();
  out.translation() += b.tail<3>();
  return out;
}

}  // namespace mspipe::synthetic
