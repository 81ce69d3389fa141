// Descriptor matching guided by geometry (ORB-SLAM's ORBmatcher): every search
// restricts candidates to a window, a pyramid-level range, an epipolar band or
// a vocabulary node, then keeps the best Hamming distance under a threshold,
// optionally only when clearly better than the second best (ratio test), and
// optionally only matches whose keypoint rotation agrees with the dominant one
// (orientation histogram of 30 bins, the three largest kept).
//
// Functions that read or write map entities must be called with
// Map::mutex() held. Rejected features (FeatureSet::rejected) never match.
#pragma once

#include <cstdint>
#include <limits>
#include <set>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "tracking/map.hpp"
#include "tracking/slam_frame.hpp"

namespace mspipe::slam {

/// Descriptor distance thresholds of ORB-SLAM.
inline constexpr int kOrbThHigh = 100;
inline constexpr int kOrbThLow = 50;

/// A map point predicted in a frame: where it should appear and at which level.
struct ProjectedPoint {
  MapPointPtr point;
  float u = 0, v = 0;
  float right_u = std::numeric_limits<float>::quiet_NaN();  ///< predicted right-image u (stereo/RGB-D), else NaN
  int level = 0;
  float view_cos = 1;  ///< cosine between the viewing ray and the point's mean direction
};

/// Whether `point` projects into the frame (positive depth, inside the image,
/// within its scale-invariance range, viewing angle with cos >= view_cos_limit),
/// and where. `frame` must have a pose.
bool project_into_frame(const SlamFrame& frame, const MapPoint& point, float view_cos_limit, ProjectedPoint* out);

class OrbMatcher {
 public:
  /// `nn_ratio`: best / second-best distance bound (1 disables the ratio test).
  explicit OrbMatcher(double nn_ratio = 0.6, bool check_orientation = true);

  /// Local-map tracking: each predicted point is matched to the best unmatched
  /// feature within th x (level scale) px (wider when view_cos is low).
  /// Returns the number of new matches written into frame.points.
  int search_by_projection(SlamFrame& frame, const std::vector<ProjectedPoint>& points, double th) const;

  /// Motion-model tracking: the last frame's points projected with the
  /// current (predicted) pose, radius th x scale around the prediction and
  /// the level range implied by forward/backward motion (stereo/RGB-D).
  int search_by_projection(SlamFrame& current, const SlamFrame& last, double th, bool monocular) const;

  /// Relocalisation: the points of `keyframe` not in `already_found`
  /// projected into the frame (which has a pose), radius th x scale.
  int search_by_projection(SlamFrame& frame, const KeyFrame& keyframe, const std::set<std::uint64_t>& already_found,
                           double th, int max_distance) const;

  /// Monocular initialisation: for each feature of f1 at pyramid levels 0 to
  /// `max_octave`, the best feature of f2 at the same level within `window` px
  /// of prev_matched[i] (updated to the new positions). matches12[i] = index in
  /// f2 or -1. Returns the match count.
  int search_for_initialization(const SlamFrame& f1, const SlamFrame& f2, std::vector<cv::Point2f>& prev_matched,
                                std::vector<int>& matches12, int window, int max_octave = 0) const;

  /// Tracking by the reference keyframe: features of the same vocabulary node
  /// matched to the keyframe's points. `matches` (one per frame feature) gets
  /// the matched points. Both need their BoW vectors.
  int search_by_bow(const KeyFrame& keyframe, const SlamFrame& frame, std::vector<MapPointPtr>& matches) const;

  /// Tracking after a large motion (no usable pose prior, BoW nodes too
  /// narrow): every keyframe point against every frame feature, best distance
  /// under kOrbThLow and the ratio test over the frame's features. Adds to
  /// `matches` (one per frame feature, resized when empty): features already
  /// matched and points already in `matches` are skipped; a feature claimed
  /// twice keeps the closer point. Returns the number of new matches.
  int search_exhaustive(const KeyFrame& keyframe, const SlamFrame& frame, std::vector<MapPointPtr>& matches) const;

  /// Between two keyframes' map points (loop closing): matches12[i] = the point
  /// of kf2 matched to feature i of kf1.
  int search_by_bow(const KeyFrame& kf1, const KeyFrame& kf2, std::vector<MapPointPtr>& matches12) const;

  /// New-point triangulation: pairs (i1, i2) of features without map points in
  /// both keyframes, same vocabulary node, within 3 sigma of the epipolar line
  /// of F12 (x2^T F12 x1 = 0 with x in undistorted pixels), not too close to
  /// kf2's epipole. `only_stereo`: keep pairs where kf1's feature has depth.
  int search_for_triangulation(const KeyFrame& kf1, const KeyFrame& kf2, const Eigen::Matrix3d& F12,
                               std::vector<std::pair<int, int>>& matches, bool only_stereo) const;

  /// Projects `points` into `keyframe`; where the best feature already has a
  /// point the one with more observations replaces the other, else the
  /// observation is added. Returns the number fused or added.
  int fuse(const KeyFramePtr& keyframe, const std::vector<MapPointPtr>& points, Map& map, double th = 3.0) const;

 private:
  double nn_ratio_;
  bool check_orientation_;
};

/// Fundamental matrix F12 with x2^T F12 x1 = 0 between two calibrated poses
/// (same camera K).
Eigen::Matrix3d fundamental_between(const Eigen::Isometry3d& T_c1_w, const Eigen::Isometry3d& T_c2_w,
                                    const Eigen::Matrix3d& K);

/// The three most populated bins of an orientation histogram (ties by lower
/// bin); a bin is dropped when it holds under 10 % of the largest.
void three_largest_bins(const std::vector<std::vector<int>>& histogram, int* i1, int* i2, int* i3);

}  // namespace mspipe::slam
