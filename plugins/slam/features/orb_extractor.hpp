// ORB features as ORB-SLAM extracts them: an image pyramid (default 8 levels,
// factor 1.2), FAST per ~30 px cell with a lower fallback threshold, a
// quadtree that spreads the keypoints evenly, intensity-centroid orientation
// and rotated BRIEF (256 bits) descriptors. OpenCV provides FAST and the
// descriptor test pattern; the pyramid, the cells and the distribution are ours.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace mspipe::slam {

struct OrbExtractorOptions {
  int num_features = 1000;     ///< over all levels, > 0
  double scale_factor = 1.2;   ///< between pyramid levels, > 1
  int num_levels = 8;          ///< >= 1
  int fast_threshold = 20;     ///< FAST threshold tried first in each cell
  int min_fast_threshold = 7;  ///< fallback in cells where the first finds nothing
  int cell_size = 30;          ///< px, >= 8
  /// Extract the pyramid levels concurrently on OpenCV's thread pool (the
  /// results are identical; cv::setNumThreads bounds the threads). Off by
  /// default: on a loaded 2-core machine waiting for the pool costs more
  /// than it saves (see bench/orb_extraction.cpp), and the SLAM's other
  /// threads already use the second core.
  bool parallel = false;
  /// Returns an empty string when valid, else a message naming the field,
  /// its value and the violated bound.
  std::string validate() const;
};

/// The features of one image. Keypoint coordinates are in level-0 pixels,
/// `octave` is the pyramid level, `size` the patch diameter at that level
/// scaled to level 0, `angle` in degrees.
struct OrbFeatures {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;  ///< N x 32, CV_8U
  /// How many of the features an extraction without the mask would have
  /// kept lie on masked pixels. The mask removes corners before the
  /// distribution, so the feature budget goes to the usable pixels instead.
  int rejected_by_mask = 0;
};

class OrbExtractor {
 public:
  /// Throws std::invalid_argument with validate()'s message when invalid.
  explicit OrbExtractor(const OrbExtractorOptions& options);

  /// `grey`: CV_8UC1. `mask`: empty, or CV_8UC1 of the same size whose
  /// nonzero pixels must not carry features (the Frame convention).
  /// Thread-safe (no mutable state).
  OrbFeatures extract(const cv::Mat& grey, const cv::Mat& mask = cv::Mat()) const;

  const OrbExtractorOptions& options() const { return options_; }
  /// scale of each level relative to level 0 (1, 1.2, 1.44, ...)
  const std::vector<float>& scale_factors() const { return scale_factors_; }
  /// squared scale of each level: the variance multiplier of a keypoint's position
  const std::vector<float>& level_sigma2() const { return level_sigma2_; }
  const std::vector<float>& inv_level_sigma2() const { return inv_level_sigma2_; }

 private:
  OrbExtractorOptions options_;
  std::vector<float> scale_factors_, level_sigma2_, inv_level_sigma2_;
  std::vector<int> features_per_level_;
};

/// Hamming distance between two 32-byte descriptors (rows of CV_8U mats).
int descriptor_distance(const cv::Mat& a, const cv::Mat& b);

}  // namespace mspipe::slam
