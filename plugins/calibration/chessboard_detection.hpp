// Chessboard corner detection with sub-pixel refinement, and the board's model points.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace mspipe::calibration {

/// Finds the inner corners of a `pattern` (inner corners per row, per column)
/// chessboard in a grey or BGR image and refines them to sub-pixel accuracy
/// (cv::findChessboardCorners + cv::cornerSubPix). Returns false, leaving
/// `corners` empty, when the whole board is not found. Any image depth is
/// accepted (stretched to 8-bit); `subpix_half_window` suits the resolution
/// (11 for camera images, about 5 for a 224x171 ToF amplitude image).
bool detect_chessboard(const cv::Mat& image, cv::Size pattern, std::vector<cv::Point2f>& corners,
                       int subpix_half_window = 11);

/// The inner corners in the board frame (z = 0), row-major as detected, `square` apart.
std::vector<cv::Point3f> chessboard_model_points(cv::Size pattern, double square);

}  // namespace mspipe::calibration
