#include "tof_stereo_fusion.hpp"

#include <cmath>
#include <limits>

#include "mspipe/error.hpp"

namespace mspipe::sensors {

namespace {

struct Projection {
  int u = -1, v = -1;
  float z = 0;
  bool inside = false;
};

Projection project(const Eigen::Vector3d& p_tof, const ColourCamera& cam) {
  Projection pr;
  const Eigen::Vector3d p = cam.T_camera_tof * p_tof;
  if (p.z() <= 1e-6) return pr;
  const Eigen::Vector2d uv = cam.model.project(p);
  pr.u = static_cast<int>(std::lround(uv.x()));
  pr.v = static_cast<int>(std::lround(uv.y()));
  pr.z = static_cast<float>(p.z());
  pr.inside = pr.u >= 0 && pr.v >= 0 && pr.u < cam.image.cols && pr.v < cam.image.rows;
  return pr;
}

cv::Vec3b colour_at(const ColourCamera& cam, const Projection& p) {
  if (cam.image.type() == CV_8UC3) return cam.image.at<cv::Vec3b>(p.v, p.u);
  const uchar g = cam.image.at<uchar>(p.v, p.u);
  return {g, g, g};
}

}  // namespace

Eigen::Isometry3d transform_from_numbers(const std::vector<double>& n) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (n.size() == 16) {
    Eigen::Matrix4d m;
    for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = n[i];
    T.matrix() = m;
    return T;
  }
  if (n.size() != 6) throw ConfigError("an extrinsic is 6 numbers (x y z roll pitch yaw) or 16 (4x4 row-major)");
  const double d = M_PI / 180.0;
  T.linear() =
      (Eigen::AngleAxisd(n[5] * d, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(n[4] * d, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(n[3] * d, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  T.translation() = Eigen::Vector3d(n[0], n[1], n[2]);
  return T;
}

PointCloud fuse_tof_stereo(const cv::Mat& depth, const CameraModel& tof, const ColourCamera& left,
                           const ColourCamera& right, const FusionOptions& o, FusionStats* stats) {
  if (depth.type() != CV_32FC1) throw DataError("(tof frame)", "ToF depth must be CV_32FC1 metres");
  if (!tof.valid()) throw DataError("(tof frame)", "the ToF camera model is not valid");
  std::vector<Eigen::Vector3d> points;
  points.reserve(depth.total());
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      const float z = depth.at<float>(v, u);
      if (z > 0 && std::isfinite(z)) points.push_back(tof.unproject(u, v, z));
    }
  // Per camera: project every point, keep the nearest depth per pixel (splatted).
  const ColourCamera* cams[2] = {&left, &right};
  std::vector<Projection> proj[2];
  cv::Mat zbuf[2];
  for (int c = 0; c < 2; ++c) {
    zbuf[c] = cv::Mat(cams[c]->image.size(), CV_32F, cv::Scalar(std::numeric_limits<float>::infinity()));
    proj[c].resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      proj[c][i] = project(points[i], *cams[c]);
      const Projection& p = proj[c][i];
      if (!p.inside) continue;
      for (int dv = -o.splat_radius_px; dv <= o.splat_radius_px; ++dv)
        for (int du = -o.splat_radius_px; du <= o.splat_radius_px; ++du) {
          const int uu = p.u + du, vv = p.v + dv;
          if (uu < 0 || vv < 0 || uu >= zbuf[c].cols || vv >= zbuf[c].rows) continue;
          float& z = zbuf[c].at<float>(vv, uu);
          z = std::min(z, p.z);
        }
    }
  }
  auto cloud = std::make_shared<PointCloud::Cloud>();
  FusionStats s;
  for (std::size_t i = 0; i < points.size(); ++i) {
    bool seen[2];
    for (int c = 0; c < 2; ++c) {
      const Projection& p = proj[c][i];
      seen[c] = p.inside && p.z <= zbuf[c].at<float>(p.v, p.u) + o.visibility_tolerance_m;
    }
    cv::Vec3b colour(128, 128, 128);
    if (seen[0] && seen[1]) {
      const cv::Vec3b a = colour_at(left, proj[0][i]), b = colour_at(right, proj[1][i]);
      for (int k = 0; k < 3; ++k) colour[k] = static_cast<uchar>((a[k] + b[k] + 1) / 2);
      ++s.from_both;
    } else if (seen[0]) {
      colour = colour_at(left, proj[0][i]);
      ++s.from_left;
    } else if (seen[1]) {
      colour = colour_at(right, proj[1][i]);
      ++s.from_right;
    } else {
      ++s.uncoloured;
      if (!o.keep_uncoloured) continue;
    }
    PointCloud::Point pt;
    const Eigen::Vector3d q = left.T_camera_tof * points[i];
    pt.x = static_cast<float>(q.x());
    pt.y = static_cast<float>(q.y());
    pt.z = static_cast<float>(q.z());
    pt.b = colour[0];
    pt.g = colour[1];
    pt.r = colour[2];
    cloud->push_back(pt);
  }
  s.points = cloud->size();
  if (stats) *stats = s;
  PointCloud out;
  out.points = cloud;
  out.frame = "left_camera";
  return out;
}

}  // namespace mspipe::sensors
