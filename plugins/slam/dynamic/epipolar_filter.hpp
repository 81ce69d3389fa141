// The epipolar dynamic-feature test (DS-SLAM; thesis section 7.2.1): a
// fundamental matrix is estimated robustly from the matches between the
// previous frame and this one; a static point's match lies on its epipolar
// line, so a feature farther than a threshold from it is dynamic.
//
// F is degenerate when the camera barely translates relative to the scene
// depth (or the scene is a plane): every epipole then fits the static points
// and RANSAC picks the one that also explains the moving points. An endoscope
// pivoting about its trocar is mostly in that case. So a homography is
// estimated too and the model is chosen by Torr's GRIC (geometric robust
// information criterion; noise from the median epipolar distance): when H
// wins, features are tested by their transfer error under H instead (a 2-D
// test, which also sees motion along the epipolar lines).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dynamic/homography_ransac.hpp"
#include "dynamic/verdict_filter.hpp"

namespace mspipe::slam {

struct EpipolarOptions {
  double threshold_px = 1.0;  ///< distance to the epipolar line above which a feature is dynamic (octave 0), > 0
  /// The threshold grows by this factor per pyramid octave of the keypoint
  /// (ORB-SLAM's 1.2); 1 gives every octave the same threshold. >= 1.
  double scale_factor = 1.2;
  double ransac_threshold_px = 1.0;  ///< inlier distance when estimating F, > 0
  double confidence = 0.999;         ///< RANSAC confidence, (0, 1)
  int max_iterations = 1000;         ///< RANSAC iterations, >= 1
  int min_matches = 15;              ///< fewer matches with the previous frame: no verdict (F is unreliable), >= 8
  enum class Model { kAuto, kFundamental, kHomography };
  Model model = Model::kAuto;  ///< kAuto: F or H by GRIC
  /// Transfer distance |x - H x_prev| above which a feature is dynamic under the homography (octave 0), > 0.
  double homography_threshold_px = 1.5;
  /// The previous frame pair's F is reused (refined on this pair's inliers)
  /// instead of a new RANSAC when its inliers here fall short of its inlier
  /// ratio on its own pair, p, by at most this many binomial standard
  /// deviations, sqrt(n p (1 - p)): the count's own sampling noise. >= 0.
  double reuse_sigmas = 2.0;
  /// RANSAC for F runs at least every this many frames (a reused F is never
  /// older than that); 1: every frame, no reuse. >= 1.
  int full_search_every = 10;
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

struct EpipolarResult {
  bool estimated = false;  ///< false: too few matches or no consensus; nothing is judged
  /// x_current^T F x_previous = 0 for static points (pixels).
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
  int estimation_matches = 0;  ///< the matches F and H were estimated from (all but the suspected ones)
  int inliers = 0;             ///< of those, within ransac_threshold_px of their epipolar line under the final F
  bool reused_f = false;       ///< F is the prior's, refined, not a new RANSAC's
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();  ///< x_current ~ H x_previous (zero when not estimated)
  int homography_inliers = 0;                   ///< estimation matches within 1.25 ransac_threshold_px under H
  bool homography = false;                      ///< the test uses H (F was degenerate)
  double sigma_px = 0.0;                        ///< robust noise estimate (1.4826 median epipolar distance)
  double gric_f = 0.0, gric_h = 0.0;            ///< the criteria (lower wins); 0 when not computed
  /// Per match: the distance tested: to the epipolar line, or the transfer distance when `homography`.
  std::vector<double> distance_px;
};

/// What the previous frame pair left: consecutive pairs of a smoothly moving
/// camera have nearly the same F and H.
struct EpipolarPrior {
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();  ///< zero: none
  double inlier_ratio = 0.0;                    ///< F's inliers / matches on its own pair
  bool may_reuse_f = false;                     ///< false: RANSAC for F regardless (full_search_every)
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();  ///< the first hypothesis of the homography search; zero: none
};

/// F by RANSAC (OpenCV's, 7-point minimal sets), or the prior's F when it
/// may be reused and explains this pair about as well as its own
/// (reuse_sigmas), then refined by the normalised 8-point fit on its inliers; H by
/// homography_ransac() after scoring the prior's H; the model choice (GRIC
/// with d = 3, k = 7 for F and d = 2, k = 8 for H, r = 4, lambda3 = 2); and
/// every match's distance. `previous[i]` and `current[i]` are one match.
/// `suspected` (empty, or one flag per match): matches left out of the
/// estimation (F, H, the model choice and its noise), still measured; when
/// fewer than min_matches are not suspected, every match is used.
/// Deterministic. Throws std::invalid_argument on mismatched sizes.
EpipolarResult epipolar_distances(const std::vector<Eigen::Vector2d>& previous,
                                  const std::vector<Eigen::Vector2d>& current, const EpipolarOptions& options,
                                  const EpipolarPrior& prior = {}, const std::vector<std::uint8_t>& suspected = {});

class EpipolarFilter : public VerdictFilter {
 public:
  explicit EpipolarFilter(const EpipolarOptions& options);  ///< throws std::invalid_argument when invalid
  explicit EpipolarFilter(const Params& params);
  static FeatureFilterInfo info();

  /// Tested: the features with a previous match, when F could be estimated.
  void evaluate(const FeatureFilterInput& input, FeatureFilterVerdict& verdict) override;
  const EpipolarResult& last_result() const { return last_; }

 private:
  EpipolarOptions options_;
  EpipolarResult last_;
  int frames_since_search_ = 0;  ///< frames whose F was reused since the last RANSAC for F
};

}  // namespace mspipe::slam
