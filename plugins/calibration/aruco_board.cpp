#include "aruco_board.hpp"

#include "grey_image.hpp"

#include <cmath>
#include <map>
#include <stdexcept>

#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "mspipe/error.hpp"
#include "mspipe/io/opencv_storage.hpp"

namespace mspipe::calibration {
namespace {

const std::map<std::string, int>& dictionaries() {
  static const std::map<std::string, int> names = {
      {"DICT_4X4_50", cv::aruco::DICT_4X4_50},
      {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
      {"DICT_4X4_250", cv::aruco::DICT_4X4_250},
      {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
      {"DICT_5X5_50", cv::aruco::DICT_5X5_50},
      {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
      {"DICT_5X5_250", cv::aruco::DICT_5X5_250},
      {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
      {"DICT_6X6_50", cv::aruco::DICT_6X6_50},
      {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
      {"DICT_6X6_250", cv::aruco::DICT_6X6_250},
      {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
      {"DICT_7X7_50", cv::aruco::DICT_7X7_50},
      {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
      {"DICT_7X7_250", cv::aruco::DICT_7X7_250},
      {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
      {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
  };
  return names;
}

Eigen::Isometry3d to_isometry(const cv::Vec3d& rvec, const cv::Vec3d& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d r;
  cv::cv2eigen(R, r);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = r;
  T.translation() = Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
  return T;
}

double reprojection_rms(const std::vector<cv::Point3f>& object, const std::vector<cv::Point2f>& image,
                        const cv::Vec3d& rvec, const cv::Vec3d& tvec, const CameraIntrinsics& camera) {
  std::vector<cv::Point2f> projected;
  cv::projectPoints(object, rvec, tvec, camera.K, camera.D, projected);
  double sum = 0.0;
  for (std::size_t i = 0; i < image.size(); ++i) {
    const cv::Point2f d = projected[i] - image[i];
    sum += d.dot(d);
  }
  return image.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(image.size()));
}

cv::Ptr<cv::aruco::DetectorParameters> detector_parameters(const ArucoOptions& options) {
  auto params = cv::aruco::DetectorParameters::create();
  if (!options.detector_params.empty()) {
    const std::string file = options.detector_params.string();
    cv::FileStorage fs;
    open_file_storage(fs, file);  // a DataError naming the file (and line) for what cannot be read
    try {
      if (!params->readDetectorParameters(fs.root()))
        throw DataError(file, "cannot read ArUco detector parameters");
    } catch (const cv::Exception& e) {  // OpenCV's raw parser message names no file
      throw DataError(file, "not an OpenCV YAML/XML file of ArUco detector parameters (" + e.err + ")");
    }
  }
  if (options.refine_corners) params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  return params;
}

}  // namespace

int aruco_dictionary_id(const std::string& name) {
  const auto it = dictionaries().find(name);
  if (it != dictionaries().end()) return it->second;
  std::string known;
  for (const auto& [n, id] : dictionaries()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown ArUco dictionary '" + name + "' (known: " + known + ")");
}

std::vector<MarkerDetection> detect_markers(const cv::Mat& image, const ArucoOptions& options) {
  if (image.empty()) throw std::invalid_argument("ArUco detection: empty image");
  const auto dictionary = cv::aruco::getPredefinedDictionary(aruco_dictionary_id(options.dictionary));
  const cv::Mat grey = to_grey8(image);
  std::vector<std::vector<cv::Point2f>> corners, rejected;
  std::vector<int> ids;
  cv::aruco::detectMarkers(grey, dictionary, corners, ids, detector_parameters(options), rejected);
  std::vector<MarkerDetection> out(ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    out[i].id = ids[i];
    for (int k = 0; k < 4; ++k) out[i].corners[k] = corners[i][k];
  }
  return out;
}

CameraIntrinsics read_camera_intrinsics(const std::filesystem::path& file) {
  CameraIntrinsics c;
  cv::FileStorage fs;
  open_file_storage(fs, file);  // a DataError naming the file (and line) for what cannot be read
  try {  // OpenCV's messages name no file: a DataError (exit 65) that does
    for (const char* key : {"camera_matrix", "K_left", "M1", "K1"})
      if (!fs[key].empty()) {
        check_matrix_node(fs[key], file, key);  // before OpenCV allocates rows x cols
        fs[key] >> c.K;
        break;
      }
    for (const char* key : {"distortion_coefficients", "D_left", "D1"})
      if (!fs[key].empty()) {
        check_matrix_node(fs[key], file, key);
        fs[key] >> c.D;
        break;
      }
    if (!fs["image_width"].empty()) c.width = static_cast<int>(fs["image_width"]);
    if (!fs["image_height"].empty()) c.height = static_cast<int>(fs["image_height"]);
  } catch (const cv::Exception& e) {
    throw DataError(file.string(), "not an OpenCV YAML/XML camera file (" + e.err + ")");
  }
  if (c.K.rows != 3 || c.K.cols != 3)
    throw DataError(file.string(), "no 3x3 camera_matrix (or K_left) in the camera file");
  c.K.convertTo(c.K, CV_64F);
  if (!c.D.empty()) c.D = c.D.reshape(1, 1), c.D.convertTo(c.D, CV_64F);
  return c;
}

std::vector<MarkerPose> estimate_marker_poses(const std::vector<MarkerDetection>& markers, double marker_length,
                                              const CameraIntrinsics& camera) {
  if (!(marker_length > 0)) throw std::invalid_argument("marker pose: the marker length must be positive");
  std::vector<std::vector<cv::Point2f>> corners;
  for (const auto& m : markers) corners.emplace_back(m.corners.begin(), m.corners.end());
  std::vector<MarkerPose> out;
  if (corners.empty()) return out;
  std::vector<cv::Vec3d> rvecs, tvecs;
  cv::aruco::estimatePoseSingleMarkers(corners, static_cast<float>(marker_length), camera.K, camera.D, rvecs, tvecs);
  const float h = static_cast<float>(marker_length / 2);
  const std::vector<cv::Point3f> object = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  for (std::size_t i = 0; i < markers.size(); ++i) {
    MarkerPose p;
    p.id = markers[i].id;
    p.T_camera_marker = to_isometry(rvecs[i], tvecs[i]);
    p.reprojection_px = reprojection_rms(object, corners[i], rvecs[i], tvecs[i], camera);
    out.push_back(p);
  }
  return out;
}

std::optional<BoardPose> estimate_grid_board_pose(const std::vector<MarkerDetection>& markers,
                                                  const GridBoardSpec& spec, const CameraIntrinsics& camera,
                                                  const ArucoOptions& options) {
  const auto dictionary = cv::aruco::getPredefinedDictionary(aruco_dictionary_id(options.dictionary));
  const auto board =
      cv::aruco::GridBoard::create(spec.markers_x, spec.markers_y, static_cast<float>(spec.marker_length),
                                   static_cast<float>(spec.marker_separation), dictionary, spec.first_marker);
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  for (const auto& m : markers) {
    corners.emplace_back(m.corners.begin(), m.corners.end());
    ids.push_back(m.id);
  }
  if (ids.empty()) return std::nullopt;
  cv::Vec3d rvec, tvec;
  const int used = cv::aruco::estimatePoseBoard(corners, ids, board, camera.K, camera.D, rvec, tvec);
  if (used <= 0) return std::nullopt;
  std::vector<cv::Point3f> object;
  std::vector<cv::Point2f> image;
  cv::aruco::getBoardObjectAndImagePoints(board, corners, ids, object, image);
  BoardPose p;
  p.T_camera_board = to_isometry(rvec, tvec);
  p.markers_used = used;
  p.reprojection_px = reprojection_rms(object, image, rvec, tvec, camera);
  return p;
}

ReferencePoints thesis_board_model(const ThesisBoard& board) {
  if (board.dots < 3) throw FrameError("thesis board: " + std::to_string(board.dots) + " dots; at least 3 are needed");
  if (!(board.radius > 0)) throw FrameError("thesis board: the radius must be positive");
  ReferencePoints p;
  p.frame = "board";
  for (int i = 0; i < board.dots; ++i) {
    const double a = (board.first_angle_deg + 360.0 * i / board.dots) * M_PI / 180.0;
    p.on_board.emplace_back(board.radius * std::cos(a), board.radius * std::sin(a), 0.0);
  }
  p.above = Eigen::Vector3d(0, 0, board.above_height);
  return p;
}

ReferencePoints thesis_board_points(const Eigen::Isometry3d& T_camera_marker, const ThesisBoard& board) {
  ReferencePoints p = thesis_board_model(board);
  for (auto& q : p.on_board) q = T_camera_marker * q;
  p.above = T_camera_marker * *p.above;
  p.frame = "camera";
  return p;
}

}  // namespace mspipe::calibration
