#include "euroc_dataset.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <Eigen/SVD>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "mspipe/error.hpp"
#include "mspipe/io/opencv_storage.hpp"
#include "mspipe/io/text_lines.hpp"
#include "mspipe/io/tum.hpp"

namespace mspipe::sensors {

namespace fs = std::filesystem;

namespace {

std::vector<double> read_numbers(const cv::FileStorage& f, const char* key, const fs::path& file, std::size_t count) {
  std::vector<double> v;
  cv::FileNode n = f[key];
  if (!n.empty() && n.isMap()) n = n["data"];
  if (!n.empty()) n >> v;
  if (v.size() != count)
    throw DataError(file.string(), std::string("'") + key + "' must have " + std::to_string(count) + " numbers, has " +
                                       std::to_string(v.size()));
  return v;
}

// Body-frame ground truth (EuRoC's data.csv: t[ns], p xyz, q wxyz, ...), as
// camera-to-world of the body.
Trajectory read_euroc_groundtruth_csv(const fs::path& file) {
  Trajectory t;
  for_each_data_line(file, [&](const std::string& line, int number) {
    std::stringstream ss(line);
    std::vector<double> v;
    for (std::string cell; std::getline(ss, cell, ',');) {
      try {
        v.push_back(std::stod(cell));
      } catch (const std::exception&) {
        throw DataError(file.string(), number, "not a number: '" + cell + "'");
      }
    }
    if (v.size() < 8) throw DataError(file.string(), number, "expected at least 8 columns");
    // stod reads 'nan' and 'inf'; a pose of them, or of a zero quaternion, is no pose (found by fuzzing).
    for (std::size_t i = 0; i < 8; ++i)
      if (!std::isfinite(v[i]))
        throw DataError(file.string(), number, "column " + std::to_string(i + 1) + " is not finite");
    const double norm = Eigen::Vector4d(v[4], v[5], v[6], v[7]).norm();
    if (std::abs(norm - 1.0) > 1e-2)
      throw DataError(file.string(), number, "quaternion norm " + std::to_string(norm) + " is not 1");
    StampedPose p;
    p.timestamp = v[0] * 1e-9;
    p.T_world_camera.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    p.T_world_camera.linear() = Eigen::Quaterniond(v[4], v[5], v[6], v[7]).normalized().toRotationMatrix();
    t.poses.push_back(p);
  });
  return t;
}

// T_BS as a rigid transform: finite, last row 0 0 0 1, a rotation to within
// what printed digits lose (1e-3), then made an exact rotation (nearest by
// SVD) where it is not one already (found by fuzzing: a T_BS with a 2 on its
// diagonal made every ground-truth pose a scaling).
Eigen::Matrix4d rigid_body_camera(Eigen::Matrix4d T, const fs::path& yaml) {
  if (!T.allFinite()) throw DataError(yaml.string(), "'T_BS' holds a number that is not finite");
  if ((T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
    throw DataError(yaml.string(), "'T_BS' is not a rigid transform: its last row must be 0 0 0 1");
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > 1e-3 || R.determinant() <= 0)
    throw DataError(yaml.string(),
                    "'T_BS' is not a rigid transform: its rotation part is not a rotation (R^T R differs "
                    "from I by " +
                        std::to_string(off) + ", determinant " + std::to_string(R.determinant()) + ")");
  if (off > 1e-9) {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    T.topLeftCorner<3, 3>() = svd.matrixU() * svd.matrixV().transpose();
  }
  return T;
}

void read_camera_keys(const cv::FileStorage& f, const fs::path& yaml, EurocCamera& cam);
EurocCamera read_camera_list(const fs::path& folder, EurocCamera& cam);

}  // namespace

EurocCamera read_euroc_camera(const fs::path& folder) {
  EurocCamera cam;
  cam.name = folder.filename().string();
  const fs::path yaml = folder / "sensor.yaml";
  if (!fs::exists(yaml)) throw DataError(yaml.string(), "missing (is this an EuRoC/ASL camera folder?)");
  cv::FileStorage f;
  open_file_storage(f, yaml);  // a DataError for what OpenCV cannot read
  try {
    read_camera_keys(f, yaml, cam);
  } catch (const cv::Exception& e) {  // a key of the wrong kind (a map where numbers belong; found by fuzzing)
    throw DataError(yaml.string(), std::string("unreadable: ") + e.what());
  }
  return read_camera_list(folder, cam);
}

namespace {

void read_camera_keys(const cv::FileStorage& f, const fs::path& yaml, EurocCamera& cam) {
  const auto intr = read_numbers(f, "intrinsics", yaml, 4);
  const auto res = read_numbers(f, "resolution", yaml, 2);
  const auto tbs = read_numbers(f, "T_BS", yaml, 16);
  cam.model.fx = intr[0];
  cam.model.fy = intr[1];
  cam.model.cx = intr[2];
  cam.model.cy = intr[3];
  cam.model.width = static_cast<int>(res[0]);
  cam.model.height = static_cast<int>(res[1]);
  std::string dist_model;
  if (!f["distortion_model"].empty()) f["distortion_model"] >> dist_model;
  if (!f["distortion_coefficients"].empty()) f["distortion_coefficients"] >> cam.model.distortion;
  if (!cam.model.distortion.empty())
    cam.model.distortion_model = dist_model == "equidistant" ? CameraModel::Distortion::kEquidistant
                                                             : CameraModel::Distortion::kRadialTangential;
  if (!f["rate_hz"].empty()) cam.rate_hz = static_cast<double>(f["rate_hz"]);
  Eigen::Matrix4d T;
  for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = tbs[i];
  cam.T_body_camera.matrix() = rigid_body_camera(T, yaml);
}

EurocCamera read_camera_list(const fs::path& folder, EurocCamera& cam) {
  const fs::path csv = folder / "data.csv";
  for_each_data_line(csv, [&](const std::string& line, int number) {
    const auto comma = line.find(',');
    if (comma == std::string::npos) throw DataError(csv.string(), number, "expected 'timestamp,filename'");
    std::int64_t ns = 0;
    try {
      std::size_t used = 0;
      ns = std::stoll(line.substr(0, comma), &used);
      if (used != comma) throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
      throw DataError(csv.string(), number, "bad timestamp '" + line.substr(0, comma) + "'");
    }
    if (!cam.timestamps_ns.empty() && ns <= cam.timestamps_ns.back())
      throw DataError(csv.string(), number, "timestamps must increase");
    cam.timestamps_ns.push_back(ns);
    cam.images.push_back(folder / "data" / trimmed(line.substr(comma + 1)));
  });
  if (cam.timestamps_ns.empty()) throw DataError(csv.string(), "no frames listed");
  return cam;
}

}  // namespace

EurocSequence::EurocSequence(const fs::path& root, const std::vector<std::string>& cameras) {
  if (cameras.empty() || cameras.size() > 2)
    throw ConfigError("cameras: give one (mono) or two (stereo) camera folders");
  mav0_ = fs::exists(root / "mav0") ? root / "mav0" : root;
  if (!fs::is_directory(mav0_)) throw DataError(root.string(), "no such dataset folder");
  for (const auto& c : cameras) cameras_.push_back(read_euroc_camera(mav0_ / c));
  if (cameras_.size() == 2) {
    const auto& a = cameras_[0].timestamps_ns;
    const auto& b = cameras_[1].timestamps_ns;
    if (a != b)
      throw DataError((mav0_ / cameras[1] / "data.csv").string(), "the stereo cameras' timestamps differ from " +
                                                                      cameras[0] + "'s (" + std::to_string(a.size()) +
                                                                      " vs " + std::to_string(b.size()) + " frames)");
  }
  // Ground truth: body frame -> camera frame of the first camera, T_WC = T_WB T_BS.
  const fs::path gt_dir = mav0_ / "state_groundtruth_estimate0";
  std::optional<Trajectory> body;
  if (fs::exists(gt_dir / "data.csv"))
    body = read_euroc_groundtruth_csv(gt_dir / "data.csv");
  else if (fs::exists(gt_dir / "groundtruth_tum.txt"))
    body = read_tum_trajectory(gt_dir / "groundtruth_tum.txt");
  if (body) {
    for (auto& p : body->poses) p.T_world_camera = p.T_world_camera * cameras_[0].T_body_camera;
    groundtruth_ = std::move(body);
  }
}

std::optional<Frame> EurocSequence::read(std::size_t index) {
  if (index >= size()) return std::nullopt;
  Frame f;
  f.timestamp = static_cast<double>(cameras_[0].timestamps_ns[index]) * 1e-9;
  f.source = cameras_[0].images[index].string();
  auto load = [](const fs::path& p) {
    cv::Mat m = cv::imread(p.string(), cv::IMREAD_UNCHANGED);
    if (m.empty()) throw DataError(p.string(), "cannot read image");
    return m;
  };
  f.image = load(cameras_[0].images[index]);
  f.camera = cameras_[0].model;
  if (cameras_.size() == 2) {
    f.right = load(cameras_[1].images[index]);
    f.camera_right = cameras_[1].model;
    f.T_left_right = cameras_[0].T_body_camera.inverse() * cameras_[1].T_body_camera;
  }
  return f;
}

}  // namespace mspipe::sensors
