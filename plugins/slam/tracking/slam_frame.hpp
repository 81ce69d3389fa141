// A frame as the SLAM sees it: ORB features in undistorted level-0 pixels, a
// grid for fast area search, per-feature stereo information (right-image u
// and depth, from stereo matching or the depth image), the bag-of-words
// vector, the map points matched to its features and its pose. Built once
// per input image by make_slam_frame(); keyframes copy the feature set.
//
// Conventions: poses are T_camera_world (world points into the camera), as in
// ORB-SLAM and bundle_adjustment.hpp; the stage turns them into
// T_world_camera for its outputs.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "features/bow_vocabulary.hpp"
#include "features/orb_extractor.hpp"
#include "geometry/bundle_adjustment.hpp"
#include "mspipe/payloads/camera_model.hpp"

namespace mspipe::slam {

class MapPoint;
class KeyFrame;
using MapPointPtr = std::shared_ptr<MapPoint>;
using KeyFramePtr = std::shared_ptr<KeyFrame>;

/// The constants of the image pyramid, shared by every frame of a run.
struct ScalePyramid {
  int levels = 8;
  double factor = 1.2;
  double log_factor = 0.0;
  std::vector<float> scale, inv_scale;    ///< per level: factor^level and its inverse
  std::vector<float> sigma2, inv_sigma2;  ///< per level: position variance multiplier (scale^2)

  static ScalePyramid make(int levels, double factor);
  /// The pyramid level at which a point of scale-invariance range
  /// [.., max_distance] is expected when seen at `distance` (clamped).
  int predict_level(double distance, double max_distance) const;
};

/// The undistorted pinhole camera the SLAM works with, its image bounds after
/// undistortion and the stereo constants.
struct SlamCamera {
  CameraModel model;  ///< as given by the frames (may carry distortion)
  double fx = 0, fy = 0, cx = 0, cy = 0, inv_fx = 0, inv_fy = 0;
  double baseline = 0.0;  ///< m; 0 for monocular
  double bf = 0.0;        ///< baseline x fx (px m); 0 for monocular
  double th_depth = 0.0;  ///< m: stereo/RGB-D points nearer than this are "close" (reliable depth)
  float min_x = 0, max_x = 0, min_y = 0, max_y = 0;  ///< undistorted image bounds
  bool distorted = false;

  Eigen::Matrix3d K() const;
  PinholeIntrinsics intrinsics() const;
  bool in_image(double u, double v) const { return u >= min_x && u < max_x && v >= min_y && v < max_y; }
  /// Undistorted level-0 positions of `keys` (copies when there is no distortion).
  std::vector<cv::KeyPoint> undistort(const std::vector<cv::KeyPoint>& keys) const;
};

/// `baseline_m`: stereo baseline (or the virtual baseline of an RGB-D camera),
/// 0 for monocular; `close_baselines`: th_depth in baselines (ORB-SLAM: 35-40).
/// Throws std::invalid_argument when the model is not usable (names the field).
SlamCamera make_slam_camera(const CameraModel& model, double baseline_m, double close_baselines);

/// Buckets of keypoint indexes over the undistorted image (ORB-SLAM's 64 x 48
/// cells), for searches in a circle around a predicted position. Each cell's
/// keypoints are stored contiguously with their position and octave (one
/// array for all cells, offsets per cell): a search reads only the cells it
/// covers, never the KeyPoint array.
class FeatureGrid {
 public:
  static constexpr int kCols = 64;
  static constexpr int kRows = 48;

  void build(const std::vector<cv::KeyPoint>& keys, const SlamCamera& camera);
  /// Indexes of the built keypoints within `radius` (box test, as ORB-SLAM)
  /// of (x, y), in octaves [min_level, max_level] (-1: unbounded), ascending.
  std::vector<int> in_area(float x, float y, float radius, int min_level = -1, int max_level = -1) const;
  /// The same into `out` (cleared first), for loops that reuse one buffer.
  void in_area(float x, float y, float radius, int min_level, int max_level, std::vector<int>& out) const;

 private:
  struct Entry {
    float x, y;
    int octave;
    int index;
  };
  float min_x_ = 0, min_y_ = 0, inv_w_ = 0, inv_h_ = 0;
  /// Cell c (col * kRows + row) holds entries_[cell_begin_[c] .. cell_begin_[c + 1]), ascending index.
  std::vector<int> cell_begin_;
  std::vector<Entry> entries_;
};

/// Everything extracted from one image; immutable once the frame is built,
/// except `rejected` (set by the dynamic-feature filters during tracking) and
/// the bag-of-words vectors (computed when first needed).
struct FeatureSet {
  std::vector<cv::KeyPoint> keys;     ///< level-0 pixels of the input image (distorted when it is)
  std::vector<cv::KeyPoint> keys_un;  ///< undistorted
  cv::Mat descriptors;                ///< N x 32 CV_8U
  /// Per feature: u in the (virtual) right image, valid where depth > 0. It
  /// can be negative: RGB-D's virtual baseline bf / depth exceeds u for close
  /// points (bf 49 px m at 7 cm: 700 px), so its sign says nothing.
  std::vector<float> right_u;
  std::vector<float> depth;  ///< per feature: depth in m, < 0 when none
  /// Per feature: nonzero when a dynamic-feature filter rejected it; a
  /// rejected feature is used neither for pose estimation nor for mapping.
  std::vector<std::uint8_t> rejected;
  FeatureGrid grid;
  BowVector bow;
  FeatureVector feature_vector;  ///< vocabulary nodes -> feature indexes (for BoW-guided matching)
  bool has_bow = false;
  cv::Mat grey;              ///< CV_8UC1 image the features come from (shared, never written)
  cv::Mat colour;            ///< CV_8UC3 BGR when the input was colour (for map point colours), else empty
  int rejected_by_mask = 0;  ///< found but dropped by the frame's mask
  /// Per feature: the class id of the frame's labels (segmentation) at its
  /// pixel; empty when the frame has no labels. Map points take the label
  /// their observations see most often (the semantic map).
  std::vector<std::uint16_t> labels;

  std::size_t size() const { return keys_un.size(); }
  /// Area search (see FeatureGrid::in_area) over keys_un, skipping rejected features.
  std::vector<int> in_area(float x, float y, float radius, int min_level = -1, int max_level = -1) const;
  /// Whether feature i has depth (and so a right-image u).
  bool has_right(std::size_t i) const { return depth[i] > 0; }
  /// Its right u for an Observation (bundle_adjustment.hpp): NaN without depth.
  double observation_right_u(std::size_t i) const {
    return has_right(i) ? static_cast<double>(right_u[i]) : std::numeric_limits<double>::quiet_NaN();
  }
  /// Computes bow/feature_vector once.
  void compute_bow(const BowVocabulary& vocabulary);
  /// The BGR colour at feature i (grey replicated when there is no colour image).
  cv::Vec3b colour_at(int i) const;
};

/// A frame being tracked.
class SlamFrame {
 public:
  std::uint64_t id = 0;    ///< position in the SLAM's input stream
  double timestamp = 0.0;  ///< s
  std::shared_ptr<const SlamCamera> camera;
  std::shared_ptr<const ScalePyramid> pyramid;
  FeatureSet features;
  std::vector<MapPointPtr> points;  ///< per feature: matched map point or null
  std::vector<bool> outliers;       ///< per feature: classified as outlier by the last pose optimisation
  KeyFramePtr reference;            ///< reference keyframe

  bool has_pose() const { return has_pose_; }
  const Eigen::Isometry3d& T_cw() const { return T_cw_; }
  Eigen::Isometry3d T_wc() const { return T_cw_.inverse(); }
  Eigen::Vector3d center() const { return T_wc_translation_; }
  void set_pose(const Eigen::Isometry3d& T_cw);

  std::size_t size() const { return features.size(); }
  /// World position of feature i from its depth (stereo/RGB-D); false when it has none.
  bool unproject(int i, Eigen::Vector3d* X_w) const;
  /// Number of features matched to a (non-outlier) map point.
  int num_matched() const;

 private:
  Eigen::Isometry3d T_cw_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d T_wc_translation_ = Eigen::Vector3d::Zero();
  bool has_pose_ = false;
};

/// The images a frame is built from. `grey`: CV_8UC1 (left/mono); `colour`:
/// optional BGR of the same image; `right`: CV_8UC1 rectified right image for
/// stereo; `depth`: CV_32FC1 metres for RGB-D (0 or NaN: none); `mask`:
/// CV_8UC1, nonzero where features must not be used.
struct FrameImages {
  cv::Mat grey, colour, right, depth, mask;
  cv::Mat labels;  ///< CV_8UC1 or CV_16UC1 class ids, the image's size; may be empty
};

struct StereoMatchingOptions;

/// Extracts features (the right image concurrently), undistorts them, builds
/// the grid, and fills right_u/depth by stereo matching or from the depth
/// image. `right_extractor` may be the same object as `extractor`.
SlamFrame make_slam_frame(std::uint64_t id, double timestamp, const FrameImages& images,
                          const std::shared_ptr<const SlamCamera>& camera,
                          const std::shared_ptr<const ScalePyramid>& pyramid, const OrbExtractor& extractor,
                          const OrbExtractor* right_extractor, const StereoMatchingOptions* stereo);

}  // namespace mspipe::slam
