#include "chessboard_detection.hpp"

#include "grey_image.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace mspipe::calibration {

bool detect_chessboard(const cv::Mat& image, cv::Size pattern, std::vector<cv::Point2f>& corners,
                       int subpix_half_window) {
  corners.clear();
  if (image.empty()) return false;
  const cv::Mat grey = to_grey8(image);
  const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;
  if (!cv::findChessboardCorners(grey, pattern, corners, flags)) {
    corners.clear();
    return false;
  }
  cv::cornerSubPix(grey, corners, cv::Size(subpix_half_window, subpix_half_window), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
  return true;
}

std::vector<cv::Point3f> chessboard_model_points(cv::Size pattern, double square) {
  std::vector<cv::Point3f> points;
  points.reserve(static_cast<std::size_t>(pattern.area()));
  for (int r = 0; r < pattern.height; ++r) {
    for (int c = 0; c < pattern.width; ++c) {
      points.emplace_back(static_cast<float>(c * square), static_cast<float>(r * square), 0.0f);
    }
  }
  return points;
}

}  // namespace mspipe::calibration
