#include "mspipe/io/calibration_yaml.hpp"
#include <cstdint>

#include <set>

#include <opencv2/core.hpp>

#include "mspipe/artifact.hpp"
#include "mspipe/error.hpp"
#include "mspipe/io/opencv_storage.hpp"

namespace mspipe {

namespace {

cv::Mat read_matrix(const cv::FileStorage& fs, const std::filesystem::path& file,
                    std::initializer_list<const char*> keys, bool required) {
  for (const char* key : keys) {
    cv::FileNode n = fs[key];
    if (n.empty()) continue;
    cv::Mat m;
    // OpenCV allocates rows x cols before it reads the data: a header of
    // 65536 x 65536, or 'rows: x', would be 32 or 64 GB (found by fuzzing).
    check_matrix_node(n, file, key);
    try {
      n >> m;
    } catch (const cv::Exception&) {
    }
    if (m.empty() && n.isMap() && !n["data"].empty()) {  // a rows/cols/data map without the opencv-matrix tag
      std::vector<double> data;
      try {
        n["data"] >> data;
      } catch (const cv::Exception&) {
      }
      const std::int64_t rows = static_cast<int>(n["rows"]), cols = static_cast<int>(n["cols"]);
      if (rows > 0 && rows * cols == static_cast<std::int64_t>(data.size()))
        m = cv::Mat(data, true).reshape(1, static_cast<int>(rows));
    }
    if (m.empty() && n.isSeq()) {
      std::vector<double> data;
      try {
        n >> data;
      } catch (const cv::Exception&) {
        throw DataError(file.string(), std::string("key '") + key + "' is a list of something other than numbers");
      }
      m = cv::Mat(data, true);
    }
    if (m.empty()) throw DataError(file.string(), std::string("key '") + key + "' is not a matrix");
    m.convertTo(m, CV_64F);
    return m;
  }
  if (required) throw DataError(file.string(), std::string("missing key '") + *keys.begin() + "'");
  return {};
}

CameraModel camera_from(const cv::Mat& K, const cv::Mat& D, int width, int height, const std::string& model,
                        const std::filesystem::path& file) {
  if (K.rows != 3 || K.cols != 3) throw DataError(file.string(), "a camera matrix must be 3x3");
  CameraModel c;
  c.width = width;
  c.height = height;
  c.fx = K.at<double>(0, 0);
  c.fy = K.at<double>(1, 1);
  c.cx = K.at<double>(0, 2);
  c.cy = K.at<double>(1, 2);
  if (!D.empty()) {
    c.distortion.assign(D.begin<double>(), D.end<double>());
    c.distortion_model =
        model == "equidistant" ? CameraModel::Distortion::kEquidistant : CameraModel::Distortion::kRadialTangential;
  }
  if (!c.valid()) throw DataError(file.string(), "camera matrix or image size is not valid");
  return c;
}

cv::Mat K_of(const CameraModel& c) { return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1); }

}  // namespace

static Calibration read_calibration_keys(const cv::FileStorage& fs, const std::filesystem::path& file);

Calibration read_calibration_file(const std::filesystem::path& file) {
  cv::FileStorage fs;
  open_file_storage(fs, file);  // a DataError naming the file (and line) for what OpenCV cannot read
  try {
    return read_calibration_keys(fs, file);
  } catch (const cv::Exception& e) {  // a key of the wrong kind (a list of texts as a matrix; found by fuzzing)
    throw DataError(file.string(), std::string("unreadable: ") + e.what());
  }
}

static Calibration read_calibration_keys(const cv::FileStorage& fs, const std::filesystem::path& file) {
  Calibration cal;
  // A file without any camera key holds transforms only (a hand-eye, a board frame).
  bool has_camera = false;
  for (const char* key : {"image_width", "K_left", "camera_matrix", "M1", "K1"}) has_camera |= !fs[key].empty();
  if (has_camera) {
    const int width = static_cast<int>(fs["image_width"]), height = static_cast<int>(fs["image_height"]);
    if (width <= 0 || height <= 0) throw DataError(file.string(), "missing or invalid image_width / image_height");
    std::string model;
    if (!fs["distortion_model"].empty()) fs["distortion_model"] >> model;
    const cv::Mat K1 = read_matrix(fs, file, {"K_left", "camera_matrix", "M1", "K1"}, true);
    const cv::Mat D1 = read_matrix(fs, file, {"D_left", "distortion_coefficients", "D1"}, false);
    cal.cameras.push_back(camera_from(K1, D1, width, height, model, file));
    const cv::Mat K2 = read_matrix(fs, file, {"K_right", "camera_matrix_right", "M2", "K2"}, false);
    if (!K2.empty()) {
      const cv::Mat D2 = read_matrix(fs, file, {"D_right", "distortion_coefficients_right", "D2"}, false);
      cal.cameras.push_back(camera_from(K2, D2, width, height, model, file));
      const cv::Mat R = read_matrix(fs, file, {"R"}, true), T = read_matrix(fs, file, {"T"}, true);
      if (R.total() != 9 || T.total() != 3) throw DataError(file.string(), "R must be 3x3 and T 3x1");
      Eigen::Isometry3d right_from_left = Eigen::Isometry3d::Identity();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) right_from_left.linear()(r, c) = R.at<double>(r, c);
        right_from_left.translation()(r) = T.at<double>(r);
      }
      cal.transforms["cam0_cam1"] = right_from_left.inverse();
    }
  }
  // Every other 4x4 matrix is a named transform; every other number an error figure.
  static const std::set<std::string> known = {"K_left",
                                              "camera_matrix",
                                              "M1",
                                              "K1",
                                              "D_left",
                                              "distortion_coefficients",
                                              "D1",
                                              "K_right",
                                              "camera_matrix_right",
                                              "M2",
                                              "K2",
                                              "D_right",
                                              "distortion_coefficients_right",
                                              "D2",
                                              "R",
                                              "T",
                                              "image_width",
                                              "image_height"};
  for (const auto& node : fs.root()) {
    const std::string name = node.name();
    if (known.count(name)) continue;
    if (node.isReal() || node.isInt()) {
      cal.errors[name] = static_cast<double>(node);
    } else if (node.isMap() && !node["rows"].empty()) {
      check_matrix_node(node, file, name);
      cv::Mat m;
      try {
        node >> m;
      } catch (const cv::Exception&) {
        continue;
      }
      if (m.rows == 4 && m.cols == 4) {
        m.convertTo(m, CV_64F);
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        for (int i = 0; i < 16; ++i) T.matrix()(i / 4, i % 4) = m.at<double>(i / 4, i % 4);
        cal.transforms[name] = T;
      }
    }
  }
  return cal;
}

void write_calibration_file(const std::filesystem::path& file, const Calibration& cal) {
  // Distortion-free cameras have no D_* key; a file may hold transforms only (a hand-eye).
  auto distortion = [](const CameraModel& c) { return cv::Mat(c.distortion, true).reshape(1, 1); };
  AtomicPath out(file);
  {
    cv::FileStorage fs(out.temp_path().string(), cv::FileStorage::WRITE);
    if (!cal.cameras.empty()) {
      const CameraModel& c = cal.cameras[0];
      fs << "image_width" << c.width << "image_height" << c.height;
      fs << "distortion_model"
         << (c.distortion_model == CameraModel::Distortion::kEquidistant ? "equidistant" : "radial-tangential");
      fs << "K_left" << K_of(c);
      if (!c.distortion.empty()) fs << "D_left" << distortion(c);
    }
    if (cal.cameras.size() > 1) {
      const CameraModel& r = cal.cameras[1];
      fs << "K_right" << K_of(r);
      if (!r.distortion.empty()) fs << "D_right" << distortion(r);
      auto it = cal.transforms.find("cam0_cam1");
      const Eigen::Isometry3d right_from_left =
          it == cal.transforms.end() ? Eigen::Isometry3d::Identity() : it->second.inverse();
      cv::Mat R(3, 3, CV_64F), T(3, 1, CV_64F);
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) R.at<double>(i, j) = right_from_left.linear()(i, j);
        T.at<double>(i) = right_from_left.translation()(i);
      }
      fs << "R" << R << "T" << T;
    }
    for (const auto& [name, T] : cal.transforms) {
      if (name == "cam0_cam1") continue;  // written as R, T
      cv::Mat m(4, 4, CV_64F);
      for (int i = 0; i < 16; ++i) m.at<double>(i / 4, i % 4) = T.matrix()(i / 4, i % 4);
      fs << name << m;
    }
    for (const auto& [name, value] : cal.errors) fs << name << value;
  }
  out.commit();
}

}  // namespace mspipe
