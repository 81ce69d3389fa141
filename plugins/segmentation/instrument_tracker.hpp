// Instrument tracking (thesis section 4.3.6, last part): Shi-Tomasi features
// are taken only inside the instrument mask and followed frame to frame with
// pyramidal Lucas-Kanade flow; a feature is dropped when its flow fails the
// forward-backward check or it lands outside the next frame's mask, and new
// ones top the set up. With depth, the masked pixels give the instrument's
// 3-D points in each frame.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "mspipe/payloads/camera_model.hpp"

namespace mspipe::segmentation {

struct InstrumentTrackerOptions {
  int max_features = 200;
  double feature_quality = 0.01;
  double feature_distance_px = 5.0;
  int mask_erode_px = 2;  ///< new features keep this far from the mask's edge
  int lk_window_px = 21;
  int lk_levels = 3;
  double max_flow_error_px = 1.0;  ///< forward-backward disagreement that drops a feature
  double reseed_fraction = 0.7;    ///< top up when fewer than this fraction of max_features remain
  int cloud_stride_px = 2;         ///< every n-th masked pixel in x and y goes into the cloud

  std::string validate() const;
};

struct TrackedFeature {
  std::uint64_t id = 0;  ///< the same while the feature is tracked
  cv::Point2f point;
  int age = 0;  ///< frames it has been tracked
};

struct ColouredPoint {
  Eigen::Vector3f position;  ///< camera frame, metres
  cv::Vec3b bgr;
};

struct InstrumentTrack {
  std::vector<TrackedFeature> features;
  bool valid = false;                ///< at least one feature
  cv::Point2d centroid;              ///< mean of the features, pixels
  std::vector<ColouredPoint> cloud;  ///< masked pixels with depth
  int tracked = 0;                   ///< features carried over from the previous frame
  int added = 0;                     ///< features new in this frame
};

class InstrumentTracker {
 public:
  explicit InstrumentTracker(const InstrumentTrackerOptions& options);

  /// One frame: image (BGR or grey), instrument mask (CV_8UC1, nonzero on the
  /// instrument, same size), depth (CV_32FC1 metres, or empty) and camera.
  InstrumentTrack update(const cv::Mat& image, const cv::Mat& mask, const cv::Mat& depth, const CameraModel& camera);

 private:
  InstrumentTrackerOptions options_;
  cv::Mat previous_;
  std::vector<TrackedFeature> features_;
  std::uint64_t next_id_ = 0;
};

}  // namespace mspipe::segmentation
