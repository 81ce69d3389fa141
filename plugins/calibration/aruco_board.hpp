// ArUco markers with OpenCV 4.6's (old, free-function) API, and the thesis's
// calibration board (section 3.2.2): one marker at the centre of a circle of
// known radius carrying the reference dots, plus a point above the board.
//
// Marker frame (cv::aruco::estimatePoseSingleMarkers): origin at the marker's
// centre, x to the right, y up, z out of the marker towards the camera. The
// dots are at radius (cos a_i, sin a_i, 0), a_i = first_angle + 360 i / n deg,
// counter-clockwise about z, and the point above is at (0, 0, above_height):
// exactly what board_frame() expects, so the world frame's z is the marker's z.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "board_frame.hpp"

namespace mspipe::calibration {

struct MarkerDetection {
  int id = -1;
  std::array<cv::Point2f, 4> corners;  ///< clockwise from the top-left corner of the marker
};

struct ArucoOptions {
  std::string dictionary = "DICT_6X6_250";  ///< any cv::aruco::PREDEFINED_DICTIONARY_NAME
  bool refine_corners = false;              ///< CORNER_REFINE_SUBPIX (off by default, as OpenCV)
  std::filesystem::path detector_params;    ///< optional OpenCV detector parameter file
};

/// The dictionary's id; throws std::invalid_argument naming the known ones.
int aruco_dictionary_id(const std::string& name);

/// Detects markers in a grey or BGR image.
std::vector<MarkerDetection> detect_markers(const cv::Mat& image, const ArucoOptions& options = {});

struct CameraIntrinsics {
  cv::Mat K;  ///< 3x3 CV_64F
  cv::Mat D;  ///< 1xN CV_64F (may be empty)
  int width = 0, height = 0;
};

/// Reads camera_matrix / distortion_coefficients (OpenCV's samples) or K_left / D_left
/// from an OpenCV YAML or XML file. Throws std::runtime_error naming the file.
CameraIntrinsics read_camera_intrinsics(const std::filesystem::path& file);

struct MarkerPose {
  int id = -1;
  Eigen::Isometry3d T_camera_marker = Eigen::Isometry3d::Identity();
  double reprojection_px = 0.0;  ///< RMS of the four corners
};

/// Pose of each detected marker of side `marker_length` (the pose's unit).
std::vector<MarkerPose> estimate_marker_poses(const std::vector<MarkerDetection>& markers, double marker_length,
                                              const CameraIntrinsics& camera);

struct GridBoardSpec {
  int markers_x = 5, markers_y = 7;  ///< OpenCV's tutorial board (gboriginal.png)
  double marker_length = 0.04;       ///< OpenCV's tutorial uses 100 px markers, 10 px apart
  double marker_separation = 0.01;
  int first_marker = 0;
};

struct BoardPose {
  Eigen::Isometry3d T_camera_board = Eigen::Isometry3d::Identity();
  int markers_used = 0;
  double reprojection_px = 0.0;  ///< RMS over the used markers' corners
};

/// Pose of a grid board (cv::aruco::estimatePoseBoard); nullopt when no marker of it was seen.
std::optional<BoardPose> estimate_grid_board_pose(const std::vector<MarkerDetection>& markers,
                                                  const GridBoardSpec& board, const CameraIntrinsics& camera,
                                                  const ArucoOptions& options = {});

/// The thesis's calibration board around its central marker.
struct ThesisBoard {
  double radius = 50.0;  ///< mm (the thesis's board)
  int dots = 8;
  double first_angle_deg = 0.0;
  double above_height = 50.0;  ///< of the point above the board, along the marker's z
};

/// The reference dots and the point above, in the board's own (marker) frame.
ReferencePoints thesis_board_model(const ThesisBoard& board);

/// The reference dots and the point above in the camera frame, from the marker's pose
/// (T_camera_marker in the board's unit). Throws FrameError for fewer than 3 dots or radius <= 0.
ReferencePoints thesis_board_points(const Eigen::Isometry3d& T_camera_marker, const ThesisBoard& board);

}  // namespace mspipe::calibration
