#include "depth_cloud.hpp"

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>

#include "model_io.hpp"

namespace mspipe::registration {

std::string DepthCloudOptions::validate() const {
  auto bad = [](const std::string& field, double value, const std::string& bound) {
    return field + " = " + std::to_string(value) + " must be " + bound;
  };
  if (stride < 1 || stride > 64) return bad("stride", stride, "in [1, 64]");
  if (!(min_depth_m >= 0)) return bad("min_depth_m", min_depth_m, ">= 0");
  if (!(max_depth_m >= 0)) return bad("max_depth_m", max_depth_m, ">= 0");
  if (max_depth_m > 0 && !(max_depth_m > min_depth_m)) return bad("max_depth_m", max_depth_m, "> min_depth_m or 0");
  if (!(noise_std_m >= 0)) return bad("noise_std_m", noise_std_m, ">= 0");
  if (!metres_per_unit(output_unit)) return "output_unit = '" + output_unit + "' must be m or mm";
  return {};
}

PointCloud depth_to_cloud(const Frame& frame, const DepthCloudOptions& o) {
  if (const auto problem = o.validate(); !problem.empty()) throw std::invalid_argument("depth to cloud: " + problem);
  if (frame.depth.empty() || frame.depth.type() != CV_32FC1)
    throw std::invalid_argument("depth to cloud: frame " + std::to_string(frame.index) +
                                " has no CV_32FC1 depth image (metres)");
  const CameraModel& cam = frame.camera;
  if (!cam.valid())
    throw std::invalid_argument("depth to cloud: frame " + std::to_string(frame.index) + " has no camera model");
  if (cam.distortion_model != CameraModel::Distortion::kNone)
    for (double k : cam.distortion)
      if (k != 0) throw std::invalid_argument("depth to cloud: the frame's camera has lens distortion; undistort it");
  const bool with_mask = o.use_mask && !frame.mask.empty() && frame.mask.size() == frame.depth.size();
  const bool with_labels = !frame.labels.empty() && frame.labels.size() == frame.depth.size();
  const bool with_colour = !frame.image.empty() && frame.image.size() == frame.depth.size() &&
                           (frame.image.type() == CV_8UC3 || frame.image.type() == CV_8UC1);
  const double scale = 1.0 / *metres_per_unit(o.output_unit);
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> noise(0.0, o.noise_std_m);
  auto points = std::make_shared<PointCloud::Cloud>();
  PointCloud out;
  for (int v = 0; v < frame.depth.rows; v += o.stride)
    for (int u = 0; u < frame.depth.cols; u += o.stride) {
      const float d = frame.depth.at<float>(v, u);
      if (!std::isfinite(d) || d <= 0 || d < o.min_depth_m || (o.max_depth_m > 0 && d > o.max_depth_m)) continue;
      if (with_mask && frame.mask.at<std::uint8_t>(v, u) != 0) continue;
      Eigen::Vector3d p = cam.unproject(u, v, d);
      if (o.noise_std_m > 0) p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      p *= scale;
      PointCloud::Point q;
      q.x = static_cast<float>(p.x());
      q.y = static_cast<float>(p.y());
      q.z = static_cast<float>(p.z());
      if (with_colour && frame.image.type() == CV_8UC3) {
        const cv::Vec3b bgr = frame.image.at<cv::Vec3b>(v, u);
        q.b = bgr[0];
        q.g = bgr[1];
        q.r = bgr[2];
      } else {
        q.r = q.g = q.b = with_colour ? frame.image.at<std::uint8_t>(v, u) : 180;
      }
      points->push_back(q);
      if (with_labels)
        out.labels.push_back(frame.labels.depth() == CV_16U ? frame.labels.at<std::uint16_t>(v, u)
                                                            : frame.labels.at<std::uint8_t>(v, u));
    }
  points->width = static_cast<std::uint32_t>(points->size());
  points->height = 1;
  out.points = points;
  out.timestamp = frame.timestamp;
  out.frame = "camera";
  out.unit = o.output_unit;
  return out;
}

}  // namespace mspipe::registration
