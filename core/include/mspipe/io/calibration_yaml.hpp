// Calibration YAML files (OpenCV FileStorage, YAML or XML): what the
// calibration stages write and every stage with a `calibration` parameter reads.
//
//   image_width, image_height            image size (pixels)
//   K_left (3x3), D_left (1xN)           the left (or only) camera; also read as
//                                        camera_matrix / distortion_coefficients
//                                        (OpenCV's samples), M1 / D1, K1 / D1
//   distortion_model                     radial-tangential (default) | equidistant
//   K_right, D_right                     the right camera (also M2 / D2, K2 / D2,
//                                        camera_matrix_right / distortion_coefficients_right)
//   R (3x3), T (3x1)                     stereo extrinsics: a left-camera point x
//                                        is R x + T in the right camera (as
//                                        cv::stereoCalibrate)
//   <name> (4x4)                         any other named rigid transform, e.g.
//                                        handeye_left; key "to_from" by convention
//   <error name> (number)                error figures, e.g. rms_left_px
#pragma once

#include <filesystem>

#include "mspipe/export.hpp"
#include "mspipe/payloads/calibration.hpp"

namespace mspipe {

/// Reads a calibration file. cameras[0] is the left (or only) camera; for a
/// stereo file cameras[1] is the right one and transforms["cam0_cam1"] maps
/// right-camera coordinates to the left camera. Other 4x4 matrices become
/// named transforms, numbers become errors. Throws DataError naming the file
/// and the missing or malformed key.
MSPIPE_API Calibration read_calibration_file(const std::filesystem::path& file);

/// Writes `calibration` in the format above (atomically).
MSPIPE_API void write_calibration_file(const std::filesystem::path& file, const Calibration& calibration);

}  // namespace mspipe
