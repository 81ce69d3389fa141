// A timestamped camera frame: mono, stereo pair, or colour + depth, with
// optional per-pixel masks and labels and the camera model(s).
//
// Images are cv::Mat, which shares pixel buffers on copy: an emitted Frame is
// immutable, so clone() a Mat before changing its pixels.
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "mspipe/payload.hpp"
#include "mspipe/payloads/camera_model.hpp"

namespace mspipe {

struct Frame {
  enum class Kind { kMono, kStereo, kRgbd };

  double timestamp = 0.0;   ///< seconds
  std::uint64_t index = 0;  ///< position in the stream, from 0
  std::string source;       ///< where it came from (file name, device)

  cv::Mat image;  ///< mono or left image: CV_8UC1 grey or CV_8UC3 BGR
  cv::Mat right;  ///< stereo right image, empty when not stereo
  cv::Mat depth;  ///< CV_32FC1 metres registered to `image` (0 or NaN: none), empty when not RGB-D
  /// CV_8UC1, nonzero where features must not be used (instruments, moving
  /// tissue). Empty: every pixel usable.
  cv::Mat mask;
  cv::Mat labels;  ///< CV_8UC1 or CV_16UC1 per-pixel class ids, empty when none

  CameraModel camera;        ///< of `image`
  CameraModel camera_right;  ///< of `right`, when stereo
  /// Pose of the right camera in the left camera's frame (stereo extrinsics).
  Eigen::Isometry3d T_left_right = Eigen::Isometry3d::Identity();

  Kind kind() const {
    if (!right.empty()) return Kind::kStereo;
    if (!depth.empty()) return Kind::kRgbd;
    return Kind::kMono;
  }
};

}  // namespace mspipe

MSPIPE_PAYLOAD(mspipe::Frame, "mspipe.Frame")
