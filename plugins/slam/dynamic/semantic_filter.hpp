// The semantic dynamic-feature filter (thesis section 7.3.3): features on
// pixels of chosen classes (per-pixel labels, e.g. from segmentation) or on
// the frame's mask (e.g. the instrument mask) are dynamic. The region can be
// dilated so that features on an object's outline, whose descriptors see the
// object, go too. Its connected regions are the objects per-object
// combinations reason about.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "dynamic/verdict_filter.hpp"

namespace mspipe::slam {

struct SemanticOptions {
  std::vector<int> classes = {1};  ///< label ids that are dynamic (Table 7.1: 1 = instrument), each in [0, 65535]
  bool use_mask = true;            ///< also the frame's mask (nonzero: dynamic)
  int dilation_px = 2;             ///< grow the region by this radius, [0, 100]
  std::string validate() const;
};

/// The dynamic region of `frame` (CV_8UC1, 255 inside), empty when the frame
/// has neither labels nor a mask to use. Throws std::invalid_argument for a
/// label or mask image of an unsupported type or another size than the image.
cv::Mat semantic_region(const Frame& frame, const SemanticOptions& options);

/// Per keypoint (rounded to its pixel): 1 where semantic_region() is set,
/// computed from the keypoints' neighbourhoods alone; empty when the frame has
/// neither labels nor a mask to use. Throws as semantic_region().
std::vector<std::uint8_t> semantic_at(const Frame& frame, const SemanticOptions& options,
                                      const std::vector<cv::KeyPoint>& keypoints);

class SemanticFilter : public VerdictFilter {
 public:
  explicit SemanticFilter(const SemanticOptions& options);  ///< throws std::invalid_argument when invalid
  explicit SemanticFilter(const Params& params);
  static FeatureFilterInfo info();

  /// Tested: every feature, when the frame has labels or a mask to use. The
  /// objects are the region's 8-connected components, segmented only when
  /// the verdict wants objects.
  void evaluate(const FeatureFilterInput& input, FeatureFilterVerdict& verdict) override;

 private:
  SemanticOptions options_;
  cv::Mat region_, components_;  // reused buffers
};

}  // namespace mspipe::slam
