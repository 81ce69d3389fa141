#include "recording_metadata.hpp"

#include <opencv2/core.hpp>

#include "mspipe/artifact.hpp"
#include "mspipe/error.hpp"
#include "mspipe/io/opencv_storage.hpp"

namespace mspipe::sensors {

namespace fs = std::filesystem;

namespace {

void write_camera(cv::FileStorage& fs, const char* key, const CameraModel& c) {
  fs << key << "{";
  fs << "width" << c.width << "height" << c.height << "fx" << c.fx << "fy" << c.fy << "cx" << c.cx << "cy" << c.cy;
  fs << "distortion_model"
     << (c.distortion_model == CameraModel::Distortion::kNone          ? "none"
         : c.distortion_model == CameraModel::Distortion::kEquidistant ? "equidistant"
                                                                       : "radial-tangential");
  fs << "distortion" << c.distortion;
  fs << "}";
}

CameraModel read_camera(const cv::FileNode& n, const fs::path& file) {
  if (n.empty() || !n.isMap()) throw DataError(file.string(), "missing camera section");
  CameraModel c;
  c.width = static_cast<int>(n["width"]);
  c.height = static_cast<int>(n["height"]);
  c.fx = static_cast<double>(n["fx"]);
  c.fy = static_cast<double>(n["fy"]);
  c.cx = static_cast<double>(n["cx"]);
  c.cy = static_cast<double>(n["cy"]);
  std::string model;
  n["distortion_model"] >> model;
  c.distortion_model = model == "equidistant"         ? CameraModel::Distortion::kEquidistant
                       : model == "radial-tangential" ? CameraModel::Distortion::kRadialTangential
                                                      : CameraModel::Distortion::kNone;
  if (!n["distortion"].empty()) n["distortion"] >> c.distortion;
  return c;
}

}  // namespace

void write_recording_metadata(const fs::path& file, const RecordingMetadata& meta) {
  AtomicPath out(file);
  {
    cv::FileStorage fs(out.temp_path().string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    fs << "frames" << static_cast<int>(meta.frames) << "depth_scale" << meta.depth_scale;
    write_camera(fs, "camera", meta.camera);
    if (meta.camera_right.valid()) {
      write_camera(fs, "camera_right", meta.camera_right);
      cv::Mat T(4, 4, CV_64F);
      for (int i = 0; i < 16; ++i) T.at<double>(i / 4, i % 4) = meta.T_left_right.matrix()(i / 4, i % 4);
      fs << "T_left_right" << T;
    }
    fs << "source"
       << "{";
    for (const auto& [k, v] : meta.source) fs << k << v;
    fs << "}";
  }
  out.commit();
}

static RecordingMetadata read_metadata_keys(const cv::FileStorage& fs, const fs::path& file);

std::optional<RecordingMetadata> read_recording_metadata(const fs::path& folder) {
  const fs::path file = folder / "metadata.yaml";
  if (!fs::exists(file)) return std::nullopt;
  cv::FileStorage fs;
  open_file_storage(fs, file);  // a DataError for what OpenCV cannot read (an empty key threw std::length_error)
  try {
    return read_metadata_keys(fs, file);
  } catch (const cv::Exception& e) {  // a key of the wrong kind (a matrix without its type; found by fuzzing)
    throw DataError(file.string(), std::string("unreadable: ") + e.what());
  }
}

static RecordingMetadata read_metadata_keys(const cv::FileStorage& fs, const fs::path& file) {
  RecordingMetadata m;
  m.frames = static_cast<std::size_t>(static_cast<int>(fs["frames"]));
  if (!fs["depth_scale"].empty()) m.depth_scale = static_cast<double>(fs["depth_scale"]);
  m.camera = read_camera(fs["camera"], file);
  if (!fs["camera_right"].empty()) {
    m.camera_right = read_camera(fs["camera_right"], file);
    cv::Mat T;
    check_matrix_node(fs["T_left_right"], file, "T_left_right");  // before OpenCV allocates rows x cols
    fs["T_left_right"] >> T;
    if (T.rows != 4 || T.cols != 4 || T.channels() != 1) throw DataError(file.string(), "T_left_right must be 4x4");
    T.convertTo(T, CV_64F);  // an integer matrix read as doubles would be read past its end
    for (int i = 0; i < 16; ++i) m.T_left_right.matrix()(i / 4, i % 4) = T.at<double>(i / 4, i % 4);
  }
  for (const auto& n : fs["source"]) {
    std::string v;
    n >> v;
    m.source[n.name()] = v;
  }
  return m;
}

}  // namespace mspipe::sensors
