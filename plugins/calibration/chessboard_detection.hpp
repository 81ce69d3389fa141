// Chessboard corner detection with sub-pixel refinement, and the board's model points.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace mspipe::calibration {

/// Finds the inner corners of a `pattern` (inner corners per row, per column)
/// chessboard in a grey or BGR image and refines them to sub-pixel accuracy
/// (cv::findChessboardCorners + cv::cornerSubPix). Returns false, leaving
/// `corners` empty, when the whole board is not found.
bool detect_chessboard(const cv::Mat& image, cv::Size pattern, std::vector<cv::Point2f>& corners);

/// The inner corners in the board frame (z = 0), row-major as detected, `square` apart.
std::vector<cv::Point3f> chessboard_model_points(cv::Size pattern, double square);

}  // namespace mspipe::calibration
