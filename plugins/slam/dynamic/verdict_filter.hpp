// Base of the built-in dynamic-feature filters: each computes a detailed
// verdict (evaluate); classify() merges its dynamic flags into the caller's.
#pragma once

#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "mspipe/slam/feature_filter.hpp"

namespace mspipe::slam {

class VerdictFilter : public FeatureFilter {
 public:
  void classify(const FeatureFilterInput& input, std::vector<std::uint8_t>& dynamic) final {
    if (dynamic.size() != input.keypoints.size())
      throw std::invalid_argument("feature filter: `dynamic` has " + std::to_string(dynamic.size()) + " entries for " +
                                  std::to_string(input.keypoints.size()) + " keypoints");
    scratch_.want_objects = false;  // classify() reports no objects
    evaluate(input, scratch_);
    for (std::size_t i = 0; i < dynamic.size(); ++i)
      if (scratch_.dynamic[i]) dynamic[i] = 1;
  }

 private:
  FeatureFilterVerdict scratch_;
};

/// Throws std::invalid_argument naming the filter when the input is inconsistent.
inline void require_consistent(const FeatureFilterInput& input, const char* filter) {
  const std::string problem = input.check();
  if (!problem.empty()) throw std::invalid_argument(std::string(filter) + " filter: " + problem);
}

/// The factor by which a keypoint's position uncertainty grows at its pyramid
/// octave: scale_factor^octave (ORB keypoints are located to about a pixel of their level).
inline double octave_scale(const cv::KeyPoint& kp, double scale_factor) {
  double s = 1.0;
  for (int o = 0; o < kp.octave; ++o) s *= scale_factor;
  return s;
}

/// A number as an options message shows it.
inline std::string format_option(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace mspipe::slam
