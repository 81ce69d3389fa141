// Image features of one frame: keypoints with their descriptors.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "mspipe/payload.hpp"

namespace mspipe {

struct Keypoints {
  double timestamp = 0.0;
  std::uint64_t frame_index = 0;
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;  ///< one row per keypoint (CV_8U for binary descriptors)
};

}  // namespace mspipe

MSPIPE_PAYLOAD(mspipe::Keypoints, "mspipe.Keypoints")
