#include "breathing/point_motion.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace mspipe::slam {

Eigen::Vector3d PointMotion::offset(double t) const {
  return sin_part * std::sin(omega * t) + cos_part * std::cos(omega * t);
}

double PointMotion::amplitude() const {
  // |s sin + c cos| peaks at the largest singular value of [s c].
  const double ss = sin_part.squaredNorm(), cc = cos_part.squaredNorm(), sc = sin_part.dot(cos_part);
  const double mean = 0.5 * (ss + cc), half_diff = 0.5 * (ss - cc);
  return std::sqrt(mean + std::sqrt(half_diff * half_diff + sc * sc));
}

PointMotion PointMotion::transformed(const Sim3& S) const {
  PointMotion m = *this;
  m.sin_part = S.s * (S.R * sin_part);
  m.cos_part = S.s * (S.R * cos_part);
  return m;
}

PointMotion PointMotion::from_sinusoid(double omega, const Eigen::Vector3d& direction, double amplitude, double phase) {
  PointMotion m;
  m.omega = omega;
  m.sin_part = direction * (amplitude * std::cos(phase));
  m.cos_part = direction * (amplitude * std::sin(phase));
  return m;
}

MotionField::MotionField(double omega, std::vector<Sample> samples, int neighbours)
    : omega_(omega), samples_(std::move(samples)), neighbours_(neighbours) {
  if (neighbours < 1)
    throw std::invalid_argument("MotionField: neighbours = " + std::to_string(neighbours) + " must be >= 1");
}

PointMotionPtr MotionField::interpolate(const Eigen::Vector3d& X) const {
  if (samples_.empty()) return nullptr;
  const std::size_t k = std::min(samples_.size(), static_cast<std::size_t>(neighbours_));
  std::vector<std::pair<double, std::size_t>> nearest;  // squared distance, sample
  nearest.reserve(samples_.size());
  for (std::size_t i = 0; i < samples_.size(); ++i) nearest.emplace_back((samples_[i].rest - X).squaredNorm(), i);
  std::partial_sort(nearest.begin(), nearest.begin() + static_cast<std::ptrdiff_t>(k), nearest.end());
  PointMotion m;
  m.omega = omega_;
  double weights = 0.0;
  for (std::size_t j = 0; j < k; ++j) {
    // 1 / distance, bounded so that a sample at the point itself does not take all the weight of a
    // noisy estimate (0.1 mm is far below the map's resolution).
    const double w = 1.0 / std::max(std::sqrt(nearest[j].first), 1e-4);
    const Sample& s = samples_[nearest[j].second];
    if (s.motion) {
      m.sin_part += w * s.motion->sin_part;
      m.cos_part += w * s.motion->cos_part;
    }
    weights += w;
  }
  m.sin_part /= weights;
  m.cos_part /= weights;
  if (m.sin_part.isZero(0.0) && m.cos_part.isZero(0.0)) return nullptr;
  return std::make_shared<const PointMotion>(m);
}

std::shared_ptr<const MotionField> MotionField::transformed(const Sim3& S) const {
  std::vector<Sample> moved;
  moved.reserve(samples_.size());
  for (const Sample& s : samples_)
    moved.push_back({S * s.rest, s.motion ? std::make_shared<const PointMotion>(s.motion->transformed(S)) : nullptr});
  return std::make_shared<const MotionField>(omega_, std::move(moved), neighbours_);
}

}  // namespace mspipe::slam
