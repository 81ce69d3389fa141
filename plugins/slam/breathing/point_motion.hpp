// Periodic motion of map points (breathing), as the SLAM uses it: a map point
// keeps its rest position and, once the breathing model is fitted, a
// displacement that is a sinusoid of the shared respiration frequency,
//
//   d(t) = s sin(w t) + c cos(w t)   (= u a sin(w t + phi): s = u a cos phi, c = u a sin phi)
//
// so tracking and mapping project it where it is at a frame's time instead of
// treating the moving tissue as static or rejecting it as dynamic.
//
// MotionField is the fitted model's points (rest positions and motions) used
// to give points created after a fit the motion of their neighbourhood
// (tissue moves smoothly): inverse-distance weighting of the nearest fitted
// points, static ones (zero motion) included, so static structures stay static.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "geometry/sim3.hpp"

namespace mspipe::slam {

struct PointMotion {
  double omega = 0.0;                                  ///< rad/s, shared by the model's points
  Eigen::Vector3d sin_part = Eigen::Vector3d::Zero();  ///< s (map units)
  Eigen::Vector3d cos_part = Eigen::Vector3d::Zero();  ///< c (map units)

  /// The displacement from the rest position at time t (s).
  Eigen::Vector3d offset(double t) const;
  /// Amplitude a = |s + i c| along the motion's direction (map units).
  double amplitude() const;
  /// The same motion after a change of world frame p -> S p (rotated, scaled).
  PointMotion transformed(const Sim3& S) const;
  /// From the model's form u a sin(w t + phi).
  static PointMotion from_sinusoid(double omega, const Eigen::Vector3d& direction, double amplitude, double phase);
};

using PointMotionPtr = std::shared_ptr<const PointMotion>;

class MotionField {
 public:
  struct Sample {
    Eigen::Vector3d rest;
    PointMotionPtr motion;  ///< null: a static point
  };
  /// `neighbours`: how many nearest samples a new point's motion comes from, >= 1.
  MotionField(double omega, std::vector<Sample> samples, int neighbours = 8);

  double omega() const { return omega_; }
  const std::vector<Sample>& samples() const { return samples_; }
  int neighbours() const { return neighbours_; }
  /// The motion of a point at rest position `X` from its nearest samples
  /// (inverse-distance weighted); null when the field has no samples or the
  /// neighbourhood is static.
  PointMotionPtr interpolate(const Eigen::Vector3d& X) const;
  /// The field after a change of world frame p -> S p.
  std::shared_ptr<const MotionField> transformed(const Sim3& S) const;

 private:
  double omega_;
  std::vector<Sample> samples_;
  int neighbours_;
};

using MotionFieldPtr = std::shared_ptr<const MotionField>;

}  // namespace mspipe::slam
