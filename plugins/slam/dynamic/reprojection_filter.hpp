// The reprojection dynamic-feature test (Zou and Tan; thesis section 7.2.1):
// a static map point reprojects onto its matched feature up to the feature's
// localisation noise, under a pose estimated robustly from the matches (not
// those suspected dynamic by a semantic filter of the same stack). A
// squared error beyond a chi-square bound of that noise marks the point as
// having moved.
#pragma once

#include <string>
#include <vector>

#include "dynamic/robust_pose.hpp"
#include "dynamic/verdict_filter.hpp"

namespace mspipe::slam {

struct ReprojectionOptions {
  RobustPoseOptions pose;     ///< the pose the errors are measured under
  double sigma_px = 1.0;      ///< std of a static feature's position at octave 0, > 0
  double scale_factor = 1.2;  ///< sigma grows by this per octave, >= 1
  /// Bound on error^2 / sigma^2 for a static point: chi-square with 2 degrees
  /// of freedom (5.991: 95 %), > 0.
  double chi2 = 5.991;
  std::string validate() const;
};

struct ReprojectionResult {
  RobustPose pose;
  std::vector<double> error_px;  ///< per keypoint; NaN where untested (no map point, behind the camera)
};

/// Every map-point match's reprojection error under the robust pose.
ReprojectionResult reprojection_errors(const FeatureFilterInput& input, const RobustPoseOptions& options);

class ReprojectionFilter : public VerdictFilter {
 public:
  explicit ReprojectionFilter(const ReprojectionOptions& options);  ///< throws std::invalid_argument when invalid
  explicit ReprojectionFilter(const Params& params);
  static FeatureFilterInfo info();

  /// Tested: the features with a map point in front of the camera, when a pose is available.
  void evaluate(const FeatureFilterInput& input, FeatureFilterVerdict& verdict) override;
  const ReprojectionResult& last_result() const { return last_; }

 private:
  ReprojectionOptions options_;
  ReprojectionResult last_;
};

}  // namespace mspipe::slam
