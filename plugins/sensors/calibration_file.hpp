// Calibration YAML files (OpenCV FileStorage), as written by the calibration
// stages and by OpenCV's own calibration samples:
//   image_width, image_height, camera_matrix (3x3), distortion_coefficients
//   [, distortion_model: radial-tangential | equidistant]
// and for a stereo rig also camera_matrix_right, distortion_coefficients_right,
// R (3x3) and T (3x1): a left-camera point x maps to R x + T in the right
// camera (cv::stereoCalibrate's convention). OpenCV's stereo sample names
// M1 D1 M2 D2 are accepted for the matrices too.
#pragma once

#include <filesystem>

#include "mspipe/payloads/calibration.hpp"

namespace mspipe::sensors {

/// Reads a calibration file. cameras[0] is the left (or only) camera; for a
/// stereo file cameras[1] is the right one and transforms["cam0_cam1"] maps
/// right-camera coordinates to the left camera. Throws DataError naming the
/// file and the missing or malformed key.
Calibration read_calibration_file(const std::filesystem::path& file);

/// Writes `calibration` in the format above (atomically).
void write_calibration_file(const std::filesystem::path& file, const Calibration& calibration);

}  // namespace mspipe::sensors
