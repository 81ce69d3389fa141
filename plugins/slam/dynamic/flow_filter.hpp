// The motion filter without labels: semi-dense optical flow against the flow
// the camera's own motion implies. Pyramidal Lucas-Kanade flow is measured at
// samples on a regular grid of the current image (back to the previous one);
// the static scene's flow is predicted from the camera's motion between the
// two frames (the tracker's prediction and the previous pose) and each
// sample's depth (the frame's depth image, else the map points seen near it);
// samples whose measured flow departs from the prediction lie on something
// that moved, and so do the features among them.
//
// Why a grid and not the features: the camera's motion is then refined on
// samples that weigh the view by area, not by texture. A banded instrument
// may hold most of the features of a frame while it covers a fifth of the
// view, and a motion estimated from the features (the epipolar filter's F,
// the reprojection filter's PnP) follows it; the grid's robust refinement
// (Huber-weighted Gauss-Newton from the prediction, without the samples a
// semantic filter suspects) follows the tissue. Without a camera motion
// (before the map exists, or lost) the static flow is a homography fitted by
// RANSAC to the samples: an endoscope pivoting about its trocar induces
// nearly one.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "dynamic/verdict_filter.hpp"

namespace mspipe::slam {

struct FlowOptions {
  int grid_step_px = 16;  ///< spacing of the flow samples (level-0 pixels), >= 4
  /// The flow is measured on the images scaled by this: at 0.5 a window
  /// covers four times the level-0 pixels at the same cost. [0.125, 1].
  double image_scale = 0.5;
  int window_px = 9;           ///< Lucas-Kanade window side (pixels of the scaled image), >= 5
  int pyramid_levels = 2;      ///< Lucas-Kanade pyramid levels above the scaled image, 0-6
  int max_lk_iterations = 10;  ///< Lucas-Kanade iterations per level, >= 1
  double min_eigen = 1e-3;     ///< samples whose window's gradient matrix has a smaller eigenvalue are not measured
                               ///< (OpenCV's minEigThreshold), > 0
  double threshold_px = 1.5;   ///< a sample moved when its flow is farther than this from the predicted one ...
  double sigmas = 3.0;         ///< ... and farther than this many robust noise sigmas of the static samples, >= 0
  double huber_px = 1.0;       ///< Huber width of the motion refinement, > 0
  int refine_iterations = 6;   ///< Gauss-Newton steps refining the predicted camera motion on the samples, >= 0
  double ransac_threshold_px = 2.0;  ///< inlier distance of the homography fallback, > 0
  int min_samples = 40;              ///< fewer measured samples with a model: no verdict, >= 8
  /// Map points are searched for a sample's depth up to this many grid cells away (beyond: the median depth of all),
  /// >= 1.
  int depth_search_cells = 4;
  /// A feature is dynamic when at least this share of the measured samples
  /// around it (the up to four nearest) moved, (0, 1].
  double min_moved_share = 0.5;
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

struct FlowResult {
  enum class Model { kNone, kCameraMotion, kHomography };
  Model model = Model::kNone;  ///< kNone: no verdict (no previous image, too few samples)
  int cols = 0, rows = 0;      ///< the grid; sample (c, r) sits at ((c + 0.5) step, (r + 0.5) step)
  /// Per sample (row-major): its distance to the predicted flow (px), NaN where not measured.
  std::vector<double> residual_px;
  std::vector<std::uint8_t> moved;  ///< per sample: 1 when it moved
  int measured = 0;                 ///< samples with a flow and a prediction
  int moved_samples = 0;
  double sigma_px = 0.0;  ///< robust noise of the static samples (1.4826 x median residual)
  double bound_px = 0.0;  ///< max(threshold_px, sigmas x sigma_px)
  /// x_previous = T_previous_current X_current (kCameraMotion), refined on the samples.
  Eigen::Isometry3d T_previous_current = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();  ///< x_previous ~ H x_current (kHomography)
};

/// The last current image's pyramid: the next frame's previous one.
struct FlowImageCache {
  cv::Mat source;  ///< the image it was built from (shares its pixels: identity by data pointer)
  std::vector<cv::Mat> pyramid;
  double scale = 0.0;
  int window_px = 0, levels = 0;
};

/// Each grid sample's flow from the current image back to the previous one
/// and its distance to the flow the static scene would have. Deterministic.
/// `cache` (optional) is filled with the current image's pyramid and
/// reused when a later call's `input.previous_grey` shares its pixels.
FlowResult flow_residuals(const FeatureFilterInput& input, const FlowOptions& options, FlowImageCache* cache = nullptr);

class FlowFilter : public VerdictFilter {
 public:
  explicit FlowFilter(const FlowOptions& options);  ///< throws std::invalid_argument when invalid
  explicit FlowFilter(const Params& params);
  static FeatureFilterInfo info();

  /// Tested: the features with a measured sample among their nearest four, when a model exists.
  void evaluate(const FeatureFilterInput& input, FeatureFilterVerdict& verdict) override;
  const FlowResult& last_result() const { return last_; }

 private:
  FlowOptions options_;
  FlowResult last_;
  FlowImageCache cache_;
};

}  // namespace mspipe::slam
