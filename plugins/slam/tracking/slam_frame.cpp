#include "tracking/slam_frame.hpp"

#include <algorithm>
#include <cmath>
#include <future>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <opencv2/calib3d.hpp>

#include "features/stereo_matching.hpp"
#include "tracking/map.hpp"

namespace mspipe::slam {

// --- ScalePyramid --------------------------------------------------------------

ScalePyramid ScalePyramid::make(int levels, double factor) {
  if (levels < 1 || !(factor > 1.0))
    throw std::invalid_argument("scale pyramid: levels must be >= 1 and factor > 1 (got " + std::to_string(levels) +
                                ", " + std::to_string(factor) + ")");
  ScalePyramid p;
  p.levels = levels;
  p.factor = factor;
  p.log_factor = std::log(factor);
  for (int i = 0; i < levels; ++i) {
    const auto s = static_cast<float>(std::pow(factor, i));
    p.scale.push_back(s);
    p.inv_scale.push_back(1.0f / s);
    p.sigma2.push_back(s * s);
    p.inv_sigma2.push_back(1.0f / (s * s));
  }
  return p;
}

int ScalePyramid::predict_level(double distance, double max_distance) const {
  if (!(distance > 0)) return 0;
  const double ratio = max_distance / distance;
  const int level = static_cast<int>(std::ceil(std::log(ratio) / log_factor));
  return std::clamp(level, 0, levels - 1);
}

// --- SlamCamera ----------------------------------------------------------------

Eigen::Matrix3d SlamCamera::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

PinholeIntrinsics SlamCamera::intrinsics() const { return {fx, fy, cx, cy, bf}; }

namespace {

cv::Mat camera_matrix(const CameraModel& m) {
  return (cv::Mat_<double>(3, 3) << m.fx, 0, m.cx, 0, m.fy, m.cy, 0, 0, 1);
}

std::vector<cv::Point2f> undistort_points(const CameraModel& m, const std::vector<cv::Point2f>& in) {
  if (in.empty()) return {};
  std::vector<cv::Point2f> out;
  const cv::Mat K = camera_matrix(m);
  const cv::Mat D(m.distortion, true);
  if (m.distortion_model == CameraModel::Distortion::kEquidistant)
    cv::fisheye::undistortPoints(in, out, K, D, cv::noArray(), K);
  else
    cv::undistortPoints(in, out, K, D, cv::noArray(), K);
  return out;
}

}  // namespace

std::vector<cv::KeyPoint> SlamCamera::undistort(const std::vector<cv::KeyPoint>& keys) const {
  if (!distorted) return keys;
  std::vector<cv::Point2f> in;
  in.reserve(keys.size());
  for (const cv::KeyPoint& k : keys) in.push_back(k.pt);
  const std::vector<cv::Point2f> out = undistort_points(model, in);
  std::vector<cv::KeyPoint> result = keys;
  for (std::size_t i = 0; i < result.size(); ++i) result[i].pt = out[i];
  return result;
}

SlamCamera make_slam_camera(const CameraModel& model, double baseline_m, double close_baselines) {
  std::ostringstream why;
  if (model.width <= 0 || model.height <= 0)
    why << "camera model: image size " << model.width << "x" << model.height << " must be positive";
  else if (!(model.fx > 0) || !(model.fy > 0))
    why << "camera model: fx = " << model.fx << " and fy = " << model.fy << " must be > 0";
  else if (!(baseline_m >= 0))
    why << "baseline " << baseline_m << " m must be >= 0";
  else if (model.distortion_model == CameraModel::Distortion::kEquidistant && model.distortion.size() != 4)
    why << "camera model: equidistant distortion needs 4 coefficients, got " << model.distortion.size();
  else if (model.distortion_model == CameraModel::Distortion::kRadialTangential &&
           !(model.distortion.size() == 4 || model.distortion.size() == 5 || model.distortion.size() == 8))
    why << "camera model: radial-tangential distortion needs 4, 5 or 8 coefficients, got " << model.distortion.size();
  if (!why.str().empty()) throw std::invalid_argument(why.str());

  SlamCamera c;
  c.model = model;
  c.fx = model.fx;
  c.fy = model.fy;
  c.cx = model.cx;
  c.cy = model.cy;
  c.inv_fx = 1.0 / c.fx;
  c.inv_fy = 1.0 / c.fy;
  c.baseline = baseline_m;
  c.bf = baseline_m * c.fx;
  c.th_depth = baseline_m * close_baselines;
  c.distorted = model.distortion_model != CameraModel::Distortion::kNone &&
                std::any_of(model.distortion.begin(), model.distortion.end(), [](double d) { return d != 0.0; });
  const auto w = static_cast<float>(model.width), h = static_cast<float>(model.height);
  if (c.distorted) {
    const std::vector<cv::Point2f> corners = undistort_points(model, {{0.0f, 0.0f}, {w, 0.0f}, {0.0f, h}, {w, h}});
    c.min_x = std::min(corners[0].x, corners[2].x);
    c.max_x = std::max(corners[1].x, corners[3].x);
    c.min_y = std::min(corners[0].y, corners[1].y);
    c.max_y = std::max(corners[2].y, corners[3].y);
  } else {
    c.max_x = w;
    c.max_y = h;
  }
  return c;
}

// --- FeatureGrid -----------------------------------------------------------------

void FeatureGrid::build(const std::vector<cv::KeyPoint>& keys, const SlamCamera& camera) {
  min_x_ = camera.min_x;
  min_y_ = camera.min_y;
  inv_w_ = static_cast<float>(kCols) / (camera.max_x - camera.min_x);
  inv_h_ = static_cast<float>(kRows) / (camera.max_y - camera.min_y);
  constexpr int kCells = kCols * kRows;
  std::vector<int> cell_of(keys.size(), -1);
  cell_begin_.assign(static_cast<std::size_t>(kCells) + 1, 0);
  for (std::size_t i = 0; i < keys.size(); ++i) {
    // floor, not ORB-SLAM's round: rounding drops the keypoints of the last half cell.
    const float fx = std::floor((keys[i].pt.x - min_x_) * inv_w_), fy = std::floor((keys[i].pt.y - min_y_) * inv_h_);
    if (!(fx >= 0 && fx < kCols && fy >= 0 && fy < kRows)) continue;  // outside the undistorted bounds (or NaN)
    const int cx = static_cast<int>(fx), cy = static_cast<int>(fy);
    cell_of[i] = cx * kRows + cy;
    ++cell_begin_[static_cast<std::size_t>(cell_of[i]) + 1];
  }
  for (std::size_t c = 0; c < static_cast<std::size_t>(kCells); ++c) cell_begin_[c + 1] += cell_begin_[c];
  entries_.resize(static_cast<std::size_t>(cell_begin_.back()));
  std::vector<int> next(cell_begin_.begin(), cell_begin_.end() - 1);
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (cell_of[i] < 0) continue;
    entries_[static_cast<std::size_t>(next[static_cast<std::size_t>(cell_of[i])]++)] = {
        keys[i].pt.x, keys[i].pt.y, keys[i].octave, static_cast<int>(i)};
  }
}

std::vector<int> FeatureGrid::in_area(float x, float y, float radius, int min_level, int max_level) const {
  std::vector<int> out;
  in_area(x, y, radius, min_level, max_level, out);
  return out;
}

void FeatureGrid::in_area(float x, float y, float radius, int min_level, int max_level, std::vector<int>& out) const {
  out.clear();
  if (cell_begin_.empty() || !(radius > 0) || !std::isfinite(x) || !std::isfinite(y)) return;
  // Cell coordinates clamped in float before the cast (a huge x would overflow int).
  const auto cell = [](float v, int n) {
    v = std::floor(v);
    return v < 0 ? -1 : v >= static_cast<float>(n) ? n : static_cast<int>(v);
  };
  const int min_cx = std::max(0, cell((x - min_x_ - radius) * inv_w_, kCols));
  const int max_cx = std::min(kCols - 1, cell((x - min_x_ + radius) * inv_w_, kCols));
  const int min_cy = std::max(0, cell((y - min_y_ - radius) * inv_h_, kRows));
  const int max_cy = std::min(kRows - 1, cell((y - min_y_ + radius) * inv_h_, kRows));
  if (min_cx > max_cx || min_cy > max_cy) return;
  // Unbounded levels as an all-accepting range, so the loop tests two integers.
  const int lo = min_level > 0 ? min_level : std::numeric_limits<int>::min();
  const int hi = max_level >= 0 ? max_level : std::numeric_limits<int>::max();
  for (int cx = min_cx; cx <= max_cx; ++cx) {
    // A column's rows are adjacent cells: one contiguous run of entries.
    const Entry* e = entries_.data() + cell_begin_[static_cast<std::size_t>(cx * kRows + min_cy)];
    const Entry* end = entries_.data() + cell_begin_[static_cast<std::size_t>(cx * kRows + max_cy) + 1];
    for (; e != end; ++e) {
      if (e->octave < lo || e->octave > hi) continue;
      if (std::fabs(e->x - x) < radius && std::fabs(e->y - y) < radius) out.push_back(e->index);
    }
  }
  std::sort(out.begin(), out.end());
}

// --- FeatureSet --------------------------------------------------------------------

std::vector<int> FeatureSet::in_area(float x, float y, float radius, int min_level, int max_level) const {
  std::vector<int> out = grid.in_area(x, y, radius, min_level, max_level);
  if (!rejected.empty())
    out.erase(
        std::remove_if(out.begin(), out.end(), [this](int i) { return rejected[static_cast<std::size_t>(i)] != 0; }),
        out.end());
  return out;
}

void FeatureSet::compute_bow(const BowVocabulary& vocabulary) {
  if (has_bow) return;
  vocabulary.transform(descriptors, &bow, &feature_vector);
  has_bow = true;
}

cv::Vec3b FeatureSet::colour_at(int i) const {
  const cv::Point2f& p = keys[static_cast<std::size_t>(i)].pt;
  const cv::Mat& img = colour.empty() ? grey : colour;
  if (img.empty()) return {128, 128, 128};
  const int x = std::clamp(static_cast<int>(std::lround(p.x)), 0, img.cols - 1);
  const int y = std::clamp(static_cast<int>(std::lround(p.y)), 0, img.rows - 1);
  if (img.type() == CV_8UC3) return img.at<cv::Vec3b>(y, x);
  const std::uint8_t g = img.at<std::uint8_t>(y, x);
  return {g, g, g};
}

// --- SlamFrame -----------------------------------------------------------------------

void SlamFrame::set_pose(const Eigen::Isometry3d& T_cw) {
  T_cw_ = T_cw;
  T_wc_translation_ = T_cw.inverse().translation();
  has_pose_ = true;
}

bool SlamFrame::unproject(int i, Eigen::Vector3d* X_w) const {
  const auto k = static_cast<std::size_t>(i);
  const float z = features.depth[k];
  if (z <= 0) return false;
  const cv::Point2f& p = features.keys_un[k].pt;
  const Eigen::Vector3d X_c((p.x - camera->cx) * z * camera->inv_fx, (p.y - camera->cy) * z * camera->inv_fy, z);
  *X_w = T_cw_.inverse() * X_c;
  return true;
}

int SlamFrame::num_matched() const {
  int n = 0;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (points[i] && !outliers[i]) ++n;
  return n;
}

SlamFrame make_slam_frame(std::uint64_t id, double timestamp, const FrameImages& images,
                          const std::shared_ptr<const SlamCamera>& camera,
                          const std::shared_ptr<const ScalePyramid>& pyramid, const OrbExtractor& extractor,
                          const OrbExtractor* right_extractor, const StereoMatchingOptions* stereo) {
  SlamFrame f;
  f.id = id;
  f.timestamp = timestamp;
  f.camera = camera;
  f.pyramid = pyramid;

  const bool is_stereo = !images.right.empty();
  std::future<OrbFeatures> right_future;
  if (is_stereo) {
    const OrbExtractor* rx = right_extractor ? right_extractor : &extractor;
    right_future = std::async(std::launch::async, [rx, &images] { return rx->extract(images.right); });
  }
  OrbFeatures left = extractor.extract(images.grey, images.mask);

  FeatureSet& fs = f.features;
  fs.keys = std::move(left.keypoints);
  fs.descriptors = left.descriptors;
  fs.rejected_by_mask = left.rejected_by_mask;
  fs.keys_un = camera->undistort(fs.keys);
  fs.grey = images.grey;
  fs.colour = images.colour;
  const std::size_t n = fs.keys.size();
  fs.right_u.assign(n, -1.0f);
  fs.depth.assign(n, -1.0f);
  fs.rejected.assign(n, 0);
  if (!images.labels.empty()) {
    fs.labels.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const int x = std::clamp(static_cast<int>(std::lround(fs.keys[i].pt.x)), 0, images.labels.cols - 1);
      const int y = std::clamp(static_cast<int>(std::lround(fs.keys[i].pt.y)), 0, images.labels.rows - 1);
      fs.labels[i] = images.labels.type() == CV_16UC1 ? images.labels.at<std::uint16_t>(y, x)
                                                      : images.labels.at<std::uint8_t>(y, x);
    }
  }

  if (is_stereo) {
    const OrbFeatures right = right_future.get();
    const StereoMatchingOptions options = stereo ? *stereo : StereoMatchingOptions{};
    StereoMatches m = match_stereo(images.grey, images.right, fs.keys, fs.descriptors, right.keypoints,
                                   right.descriptors, pyramid->scale, camera->fx, camera->bf, options);
    fs.right_u = std::move(m.right_u);
    fs.depth = std::move(m.depth);
  } else if (!images.depth.empty()) {
    StereoMatches m = depth_to_stereo(images.depth, fs.keys, fs.keys_un, camera->bf);
    fs.right_u = std::move(m.right_u);
    fs.depth = std::move(m.depth);
  }
  fs.grid.build(fs.keys_un, *camera);
  f.points.assign(n, nullptr);
  f.outliers.assign(n, false);
  return f;
}

}  // namespace mspipe::slam
