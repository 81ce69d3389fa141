// Stereo correspondences for a rectified pair (ORB-SLAM2's scheme): each left
// feature is matched by descriptor to the right features lying on the same
// rows (within the keypoint's scale) and at a plausible disparity, then its
// right position is refined by sum-of-absolute-differences over an 11 x 11
// patch at the keypoint's pyramid level and a parabola through the three best
// costs (sub-pixel). Matches whose patch cost is far above the median are dropped.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace mspipe::slam {

struct StereoMatchingOptions {
  int max_descriptor_distance = 75;  ///< Hamming, (TH_HIGH + TH_LOW) / 2 in ORB-SLAM
  int patch_radius = 5;              ///< SAD window half size (px at the keypoint's level)
  int search_radius = 5;             ///< SAD search half range around the descriptor match (px at that level)
  double outlier_factor = 2.1;       ///< drop matches with SAD above factor x median (ORB-SLAM: 1.5 x 1.4)
  std::string validate() const;
};

struct StereoMatches {
  std::vector<float> right_u;  ///< per left feature, valid where depth > 0 (negative for close RGB-D points)
  std::vector<float> depth;    ///< per left feature, m, < 0 when unmatched
  int matched = 0;
};

/// `left`/`right`: rectified CV_8UC1 images of equal size; keypoints in
/// level-0 pixels with octave set; `scale_factors[level]` as the extractor's;
/// `bf` = baseline x fx (px m); disparities are accepted in (0, fx] (depth of
/// at least one baseline).
StereoMatches match_stereo(const cv::Mat& left, const cv::Mat& right, const std::vector<cv::KeyPoint>& left_keys,
                           const cv::Mat& left_descriptors, const std::vector<cv::KeyPoint>& right_keys,
                           const cv::Mat& right_descriptors, const std::vector<float>& scale_factors, double fx,
                           double bf, const StereoMatchingOptions& options = {});

/// Right-image u and depth of each keypoint from a registered depth image
/// (CV_32FC1 m; 0, NaN or negative: none), read at the raw keypoint position
/// and assigned to the undistorted one: right_u = u_un - bf / depth.
StereoMatches depth_to_stereo(const cv::Mat& depth, const std::vector<cv::KeyPoint>& keys,
                              const std::vector<cv::KeyPoint>& keys_un, double bf);

}  // namespace mspipe::slam
