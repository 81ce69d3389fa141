#include "camera_effects.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace mspipe::synthetic {
namespace {

cv::Mat camera_matrix(const CameraModel& c) {
  return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
}

}  // namespace

Eigen::Vector2d project_distorted(const CameraModel& c, const Eigen::Vector3d& p) {
  if (c.distortion_model != CameraModel::Distortion::kRadialTangential || c.distortion.size() < 4) return c.project(p);
  const double x = p.x() / p.z(), y = p.y() / p.z(), r2 = x * x + y * y;
  const std::vector<double>& d = c.distortion;
  const double k3 = d.size() > 4 ? d[4] : 0.0;
  const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * k3));
  const double xd = x * radial + 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x);
  const double yd = y * radial + d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y;
  return {c.fx * xd + c.cx, c.fy * yd + c.cy};
}

CameraEffects::CameraEffects(const CameraEffectsOptions& options, const CameraModel& pinhole)
    : options_(options), render_camera_(pinhole), output_camera_(pinhole) {
  const int w = pinhole.width, h = pinhole.height;
  if (options_.distortion) {
    std::vector<double> d = options_.distortion_coefficients;
    d.resize(5, 0.0);
    output_camera_.distortion_model = CameraModel::Distortion::kRadialTangential;
    output_camera_.distortion = d;
    // The undistorted normalised coordinates of every output pixel.
    std::vector<cv::Point2f> px;
    px.reserve(static_cast<std::size_t>(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) px.emplace_back(static_cast<float>(x), static_cast<float>(y));
    std::vector<cv::Point2f> norm;
    cv::undistortPoints(px, norm, camera_matrix(pinhole), d, cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 40, 1e-9));
    double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
    for (const cv::Point2f& p : norm) {
      x0 = std::min<double>(x0, p.x), x1 = std::max<double>(x1, p.x);
      y0 = std::min<double>(y0, p.y), y1 = std::max<double>(y1, p.y);
    }
    // A canvas with the same focal lengths, wide enough for all of them (+2 px for bilinear taps).
    render_camera_.cx = -x0 * pinhole.fx + 2;
    render_camera_.cy = -y0 * pinhole.fy + 2;
    render_camera_.width = static_cast<int>(std::ceil((x1 - x0) * pinhole.fx)) + 5;
    render_camera_.height = static_cast<int>(std::ceil((y1 - y0) * pinhole.fy)) + 5;
    map_x_.create(h, w, CV_32FC1);
    map_y_.create(h, w, CV_32FC1);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const cv::Point2f& p = norm[static_cast<std::size_t>(y) * w + x];
        map_x_.at<float>(y, x) = static_cast<float>(render_camera_.fx * p.x + render_camera_.cx);
        map_y_.at<float>(y, x) = static_cast<float>(render_camera_.fy * p.y + render_camera_.cy);
      }
  }
  vignette_.create(h, w, CV_32FC1);
  const double r_corner = std::hypot(0.5 * w, 0.5 * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double r = std::hypot(x - pinhole.cx, y - pinhole.cy) / r_corner;
      vignette_.at<float>(y, x) =
          options_.vignetting ? static_cast<float>(1.0 - options_.vignetting_strength * r * r) : 1.0f;
    }
}

cv::Mat CameraEffects::distort(const cv::Mat& rendered, bool nearest) const {
  if (!options_.distortion || rendered.empty()) return rendered;
  cv::Mat out;
  cv::remap(rendered, out, map_x_, map_y_, nearest ? cv::INTER_NEAREST : cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return out;
}

cv::Mat CameraEffects::motion_flow(const cv::Mat& depth, const Eigen::Isometry3d& T_before_now) const {
  const CameraModel& c = render_camera_;
  cv::Mat flow(depth.size(), CV_32FC2, cv::Scalar(0, 0));
  const Eigen::Matrix3d R = T_before_now.linear();
  const Eigen::Vector3d t = T_before_now.translation();
  for (int y = 0; y < depth.rows; ++y) {
    const float* d = depth.ptr<float>(y);
    cv::Vec2f* f = flow.ptr<cv::Vec2f>(y);
    for (int x = 0; x < depth.cols; ++x) {
      // Background (no depth): far away, only the rotation moves it.
      const double z = d[x] > 0 ? d[x] : 1e3;
      const Eigen::Vector3d p = R * c.unproject(x, y, z) + t;
      if (p.z() <= 1e-6) continue;
      const Eigen::Vector2d q = c.project(p);
      f[x] = cv::Vec2f(static_cast<float>(q.x() - x), static_cast<float>(q.y() - y));
    }
  }
  return flow;
}

void CameraEffects::motion_blur(cv::Mat& image, const cv::Mat& flow) {
  double max_len = 0;
  for (int y = 0; y < flow.rows; ++y) {
    const cv::Vec2f* f = flow.ptr<cv::Vec2f>(y);
    for (int x = 0; x < flow.cols; ++x) max_len = std::max<double>(max_len, std::hypot(f[x][0], f[x][1]));
  }
  if (max_len < 0.25) return;  // under a quarter pixel: invisible
  const int samples = std::clamp(static_cast<int>(std::ceil(max_len)) + 1, 2, 12);
  cv::Mat acc(image.size(), CV_32FC(image.channels()), cv::Scalar::all(0));
  cv::Mat mx(flow.size(), CV_32FC1), my(flow.size(), CV_32FC1), sample, sample_f;
  for (int i = 0; i < samples; ++i) {
    const float a = static_cast<float>(i) / static_cast<float>(samples - 1);
    for (int y = 0; y < flow.rows; ++y) {
      const cv::Vec2f* f = flow.ptr<cv::Vec2f>(y);
      float* px = mx.ptr<float>(y);
      float* py = my.ptr<float>(y);
      for (int x = 0; x < flow.cols; ++x) {
        px[x] = static_cast<float>(x) + a * f[x][0];
        py[x] = static_cast<float>(y) + a * f[x][1];
      }
    }
    cv::remap(image, sample, mx, my, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    sample.convertTo(sample_f, CV_32F);
    acc += sample_f;
  }
  acc.convertTo(image, image.type(), 1.0 / samples);
}

double CameraEffects::exposure_gain(const cv::Mat& image, double t) const {
  if (!options_.auto_exposure) return 1.0;
  // Centre-weighted metering: the middle half of the image counts twice.
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  const cv::Rect centre(grey.cols / 4, grey.rows / 4, grey.cols / 2, grey.rows / 2);
  const double mean = (cv::mean(grey)[0] + cv::mean(grey(centre))[0]) / 2.0;
  const double full = options_.exposure_target / std::max(mean, 1.0);
  const double gain = std::pow(full, options_.exposure_strength);
  const double hunt = 1.0 + options_.exposure_hunting * std::sin(2.0 * M_PI * t / options_.exposure_hunting_period_s);
  return std::clamp(gain * hunt, 0.25, 4.0);
}

double CameraEffects::vignetting(double u, double v) const {
  const int x = std::clamp(static_cast<int>(std::lround(u)), 0, vignette_.cols - 1);
  const int y = std::clamp(static_cast<int>(std::lround(v)), 0, vignette_.rows - 1);
  return vignette_.at<float>(y, x);
}

void CameraEffects::expose(cv::Mat& image, double gain, std::uint64_t seed) const {
  cv::Mat f;
  image.convertTo(f, CV_32F, gain);
  std::vector<cv::Mat> ch;
  cv::split(f, ch);
  cv::RNG rng(seed);
  cv::Mat g(image.size(), CV_32FC1), sd;
  for (cv::Mat& c : ch) {
    c = c.mul(vignette_);
    if (!options_.noise) continue;
    // Shot noise grows with the signal; read noise does not.
    cv::max(c, 0.0, sd);
    sd = sd * options_.shot_noise_gain + options_.read_noise_dn * options_.read_noise_dn;
    cv::sqrt(sd, sd);
    rng.fill(g, cv::RNG::NORMAL, 0.0, 1.0);
    c += g.mul(sd);
  }
  cv::merge(ch, f);
  f.convertTo(image, CV_8UC3);
}

}  // namespace mspipe::synthetic
