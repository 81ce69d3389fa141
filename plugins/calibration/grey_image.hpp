// The 8-bit grey image the OpenCV detectors want, from whatever a frame holds:
// BGR or BGRA colour, or a grey image of another depth (a ToF amplitude image,
// 16-bit cameras), stretched to 0..255.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace mspipe::calibration {

inline cv::Mat to_grey8(const cv::Mat& image) {
  cv::Mat grey = image;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  if (image.channels() == 4) cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  if (grey.depth() != CV_8U) cv::normalize(grey, grey, 0, 255, cv::NORM_MINMAX, CV_8U);
  return grey;
}

}  // namespace mspipe::calibration
