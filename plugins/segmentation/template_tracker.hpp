// Recognition and tracking of an object from a template image (thesis section
// 4.2.1, its Algorithm 1): template matching finds the object (eq. 4.1,
// TM_CCORR_NORMED, or the zero-mean TM_CCOEFF_NORMED) when the best score
// passes a threshold; then Shi-Tomasi features inside its bounding box are
// tracked with pyramidal Lucas-Kanade flow, the box follows their median
// motion, and the object is declared lost (and searched for again by
// matching) when too few features survive, the box leaves the image or the
// box no longer looks like the template. With a depth image the box's centre
// is projected to 3-D and differentiated for a velocity.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "mspipe/payloads/camera_model.hpp"

namespace mspipe::segmentation {

struct TemplateTrackerOptions {
  /// cv::TM_CCORR_NORMED (thesis eq. 4.1) or cv::TM_CCOEFF_NORMED.
  int match_method = 3;           // cv::TM_CCORR_NORMED
  double match_threshold = 0.95;  ///< best matching score that counts as recognised
  /// While tracking, the box's own matching score below this declares the object lost.
  double keep_threshold = 0.85;
  int max_features = 60;          ///< Shi-Tomasi corners seeded in the box
  double feature_quality = 0.01;  ///< relative to the best corner
  double feature_distance_px = 3.0;
  int min_features = 8;            ///< fewer tracked features: lost
  int lk_window_px = 21;           ///< Lucas-Kanade window side (odd)
  int lk_levels = 3;               ///< pyramid levels above the base
  double max_flow_error_px = 1.0;  ///< forward-backward disagreement that drops a feature
  double reseed_fraction = 0.5;    ///< reseed the features when fewer than this fraction survive
  int depth_window_px = 5;         ///< half side of the window whose median depth is the box's

  std::string validate() const;
};

struct TemplateTrack {
  bool tracked = false;       ///< the object's position is known in this frame
  bool detected = false;      ///< found by matching in this frame (first frame or after a loss)
  cv::Rect2d box;             ///< where the template lies, pixels
  cv::Point2d centre;         ///< centre of the box
  double score = 0.0;         ///< matching score of the box (NaN when the box leaves the image)
  int features = 0;           ///< tracked features
  bool has_position = false;  ///< a depth was available at the centre
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< camera frame, metres
  bool has_velocity = false;                           ///< positions in this and the previous frame
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< metres per second
};

class TemplateTracker {
 public:
  /// `templ` is a BGR or grey image of the object. Throws std::invalid_argument
  /// for an empty template or bad options.
  TemplateTracker(const cv::Mat& templ, const TemplateTrackerOptions& options);

  /// One frame (BGR or grey); `depth` CV_32FC1 metres or empty; `camera` for
  /// the 3-D position (ignored without depth). Throws std::invalid_argument when
  /// the template is larger than the image.
  TemplateTrack update(const cv::Mat& image, const cv::Mat& depth, const CameraModel& camera, double timestamp);

  const TemplateTrack& last() const { return last_; }
  int detections() const { return detections_; }  ///< times the object was (re)found
  int losses() const { return losses_; }          ///< times it was lost

 private:
  bool detect(const cv::Mat& grey, TemplateTrack& track);
  void seed_features(const cv::Mat& grey, const cv::Rect2d& box);
  double box_score(const cv::Mat& grey, const cv::Rect2d& box) const;
  void locate_3d(const cv::Mat& depth, const CameraModel& camera, double timestamp, TemplateTrack& track);

  TemplateTrackerOptions options_;
  cv::Mat template_;  // grey
  cv::Mat previous_;
  std::vector<cv::Point2f> points_;
  std::size_t seeded_ = 0;
  TemplateTrack last_;
  double last_time_ = 0.0;
  int detections_ = 0, losses_ = 0;
};

}  // namespace mspipe::segmentation
