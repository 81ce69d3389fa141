// The appearance dynamic-feature test of the thesis's section 7.2. First a
// scene-change test: the grey histogram of the current frame is correlated
// (cv::compareHist, HISTCMP_CORREL) with those of the covisible keyframes;
// when a correlation falls below K the scene may have changed, and each map
// point is checked: its patch B(p) around its projection p in the keyframe is
// compared with the current image around its projection p' under the robust
// pose, through the affine warp A the point's depth and the two poses induce,
// allowing a small shift d for depth and pose errors (eq. 7.2):
//   D(p) = min_d (1/|B|) sum_{a in B(p)} | I_a - I'(p' + A (a - p) + d) |.
// A point whose D(p) exceeds a threshold has moved or is occluded.
//
// Departure from eq. 7.2: each patch is normalised to zero mean and unit
// standard deviation before the difference (the endoscope's light moves with
// the camera, so brightness and contrast change between views), so D is in
// units of the patch's standard deviation: about 0 for the same texture, 1.1
// for unrelated ones.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "dynamic/robust_pose.hpp"
#include "dynamic/verdict_filter.hpp"

namespace mspipe::slam {

struct AppearanceOptions {
  /// K: a keyframe whose histogram correlation with the current frame is
  /// below this means the scene may have changed; 1 checks every frame. [-1, 1].
  /// Default 1: on the synthetic endoscope the correlation stayed at
  /// 0.983-0.9999 between views 1-10 frames apart while instruments moved
  /// (a whole-image histogram barely sees a change in a tenth of the view), so
  /// a lower K is a speed-up for scenes whose changes are large, not a default.
  double correlation_threshold = 1.0;
  int histogram_bins = 64;       ///< grey-level bins, [2, 256]
  int max_references = 3;        ///< keyframes compared (the best covisible ones), >= 1
  int patch_radius = 4;          ///< B(p) is (2r+1)^2 pixels, [1, 15]
  int search_radius = 2;         ///< shifts d in [-s, s]^2 pixels, [0, 8]
  double max_difference = 0.55;  ///< D(p) above which a point has moved (normalised units), > 0
  double min_contrast = 4.0;     ///< grey-level std floor of a patch (flat patches carry no evidence), > 0
  RobustPoseOptions pose;        ///< the current pose the points are projected with
  std::string validate() const;
};

/// HISTCMP_CORREL of the grey histograms of two CV_8UC1 images.
double histogram_correlation(const cv::Mat& a, const cv::Mat& b, int bins);

/// D(p) of eq. 7.2 (normalised as above) between the patch of `reference`
/// at `p` and `current` at `p_current` warped by `A` (reference pixel offsets
/// to current pixel offsets), minimised over integer shifts within
/// `search_radius` (applied in the warped patch's frame). NaN when a window
/// leaves an image or A is degenerate. The search stops at the first shift
/// whose difference is below `accept_below` and returns that difference (the
/// verdict "at most accept_below" is then exact; the default searches all).
double patch_difference(const cv::Mat& reference, const Eigen::Vector2d& p, const cv::Mat& current,
                        const Eigen::Vector2d& p_current, const Eigen::Matrix2d& A, int patch_radius, int search_radius,
                        double min_contrast, double accept_below = -1.0);

struct AppearanceResult {
  /// Per compared keyframe; empty when K >= 1 (every frame is checked, no
  /// histogram is computed).
  std::vector<double> correlation;
  bool scene_changed = false;  ///< some correlation below K (with K >= 1: a keyframe to compare with)
  RobustPose pose;
  /// Per keypoint D(p), or, for a static point, the first difference found
  /// below max_difference; NaN where untested.
  std::vector<double> difference;
  std::vector<int> reference;  ///< per keypoint: the keyframe used, -1 where untested
};

AppearanceResult appearance_differences(const FeatureFilterInput& input, const AppearanceOptions& options);

class AppearanceFilter : public VerdictFilter {
 public:
  explicit AppearanceFilter(const AppearanceOptions& options);  ///< throws std::invalid_argument when invalid
  explicit AppearanceFilter(const Params& params);
  static FeatureFilterInfo info();

  /// Tested: the features with a map point that projects into a compared
  /// keyframe and the current image, when the scene-change test fires.
  void evaluate(const FeatureFilterInput& input, FeatureFilterVerdict& verdict) override;
  const AppearanceResult& last_result() const { return last_; }

 private:
  AppearanceOptions options_;
  AppearanceResult last_;
};

}  // namespace mspipe::slam
