#include "dynamic/flow_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/video/tracking.hpp>

namespace mspipe::slam {

std::string FlowOptions::validate() const {
  if (grid_step_px < 4) return "grid_step_px = " + std::to_string(grid_step_px) + " is below the minimum 4";
  if (window_px < 5) return "window_px = " + std::to_string(window_px) + " is below the minimum 5";
  if (!(image_scale >= 0.125 && image_scale <= 1))
    return "image_scale = " + format_option(image_scale) + " is outside [0.125, 1]";
  if (max_lk_iterations < 1)
    return "max_lk_iterations = " + std::to_string(max_lk_iterations) + " is below the minimum 1";
  if (pyramid_levels < 0 || pyramid_levels > 6)
    return "pyramid_levels = " + std::to_string(pyramid_levels) + " is outside [0, 6]";
  if (!(min_eigen > 0)) return "min_eigen = " + format_option(min_eigen) + " must be > 0";
  if (!(threshold_px > 0)) return "threshold_px = " + format_option(threshold_px) + " must be > 0";
  if (!(sigmas >= 0)) return "sigmas = " + format_option(sigmas) + " is below the minimum 0";
  if (!(huber_px > 0)) return "huber_px = " + format_option(huber_px) + " must be > 0";
  if (refine_iterations < 0)
    return "refine_iterations = " + std::to_string(refine_iterations) + " is below the minimum 0";
  if (!(ransac_threshold_px > 0)) return "ransac_threshold_px = " + format_option(ransac_threshold_px) + " must be > 0";
  if (min_samples < 8) return "min_samples = " + std::to_string(min_samples) + " is below the minimum 8";
  if (depth_search_cells < 1)
    return "depth_search_cells = " + std::to_string(depth_search_cells) + " is below the minimum 1";
  if (!(min_moved_share > 0 && min_moved_share <= 1))
    return "min_moved_share = " + format_option(min_moved_share) + " is outside (0, 1]";
  return {};
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool has_distortion(const CameraModel& m) {
  if (m.distortion_model == CameraModel::Distortion::kNone) return false;
  return std::any_of(m.distortion.begin(), m.distortion.end(), [](double k) { return k != 0.0; });
}

cv::Matx33d cv_k(const CameraModel& m) { return {m.fx, 0, m.cx, 0, m.fy, m.cy, 0, 0, 1}; }

/// Undistorted pixels of `camera` to pixels of the captured image.
std::vector<cv::Point2f> to_image(const std::vector<cv::Point2f>& undistorted, const CameraModel& camera,
                                  const CameraModel& image) {
  if (!has_distortion(image)) return undistorted;
  std::vector<cv::Point3f> rays;
  rays.reserve(undistorted.size());
  for (const cv::Point2f& p : undistorted)
    rays.emplace_back(static_cast<float>((p.x - camera.cx) / camera.fx),
                      static_cast<float>((p.y - camera.cy) / camera.fy), 1.0f);
  std::vector<cv::Point2f> out;
  const cv::Vec3d zero(0, 0, 0);
  if (image.distortion_model == CameraModel::Distortion::kEquidistant)
    cv::fisheye::projectPoints(rays, out, zero, zero, cv_k(image), image.distortion);
  else
    cv::projectPoints(rays, zero, zero, cv_k(image), image.distortion, out);
  return out;
}

/// Pixels of the captured image to undistorted pixels of `camera`.
std::vector<cv::Point2f> to_undistorted(const std::vector<cv::Point2f>& raw, const CameraModel& camera,
                                        const CameraModel& image) {
  if (!has_distortion(image) || raw.empty()) return raw;
  std::vector<cv::Point2f> out;
  if (image.distortion_model == CameraModel::Distortion::kEquidistant)
    cv::fisheye::undistortPoints(raw, out, cv_k(image), image.distortion, cv::noArray(), cv_k(camera));
  else
    cv::undistortPoints(raw, out, cv_k(image), image.distortion, cv::noArray(), cv_k(camera));
  return out;
}

double median_of(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

/// Per sample: its depth in the current camera (0: unknown). From the
/// frame's depth image when it has one, else the median depth (under the
/// predicted pose) of the map points matched near the sample.
std::vector<double> sample_depths(const FeatureFilterInput& input, const std::vector<cv::Point2f>& raw, int cols,
                                  int rows, int step, int search_cells) {
  const std::size_t n = static_cast<std::size_t>(cols) * static_cast<std::size_t>(rows);
  std::vector<double> depth(n, 0.0);
  const cv::Mat* image = input.frame ? &input.frame->depth : nullptr;
  if (image && !image->empty() && image->type() == CV_32FC1 && image->size() == input.grey.size()) {
    for (std::size_t s = 0; s < n; ++s) {
      const int x = cvRound(raw[s].x), y = cvRound(raw[s].y);
      if (x < 0 || y < 0 || x >= image->cols || y >= image->rows) continue;
      const float d = image->at<float>(y, x);
      if (std::isfinite(d) && d > 0) depth[s] = d;
    }
    return depth;
  }
  std::vector<std::vector<double>> cell(n);
  for (std::size_t i = 0; i < input.keypoints.size(); ++i) {
    if (!input.has_map_point[i]) continue;
    const double z = (input.T_camera_world_predicted * input.map_point_world[i]).z();
    if (!(z > 0)) continue;
    const int c = static_cast<int>(input.keypoints[i].pt.x) / step,
              r = static_cast<int>(input.keypoints[i].pt.y) / step;
    if (c < 0 || r < 0 || c >= cols || r >= rows) continue;
    cell[static_cast<std::size_t>(r * cols + c)].push_back(z);
  }
  std::vector<double> all;
  for (const auto& v : cell) all.insert(all.end(), v.begin(), v.end());
  // Far from every map point (inside a large instrument, which the map does
  // not hold) the static scene is taken at the map's median depth: what is
  // predicted there is the tissue's flow, which a moving object departs from.
  const double fallback = median_of(all);
  if (!std::isfinite(fallback)) return depth;
  std::vector<double> near;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      near.clear();
      // The smallest square around the sample holding three map points (a
      // median that one wrong point cannot set), else whatever the widest holds.
      for (int radius = 0; radius <= search_cells && near.size() < 3; ++radius) {
        near.clear();
        for (int rr = std::max(0, r - radius); rr <= std::min(rows - 1, r + radius); ++rr)
          for (int cc = std::max(0, c - radius); cc <= std::min(cols - 1, c + radius); ++cc) {
            const auto& v = cell[static_cast<std::size_t>(rr * cols + cc)];
            near.insert(near.end(), v.begin(), v.end());
          }
      }
      depth[static_cast<std::size_t>(r * cols + c)] = near.empty() ? fallback : median_of(near);
    }
  return depth;
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

/// Refines T (x_previous = T x_current) so that the points project onto
/// their measured previous pixels: iteratively reweighted Gauss-Newton whose
/// Huber width follows the residuals' robust scale (never below `huber`),
/// samples beyond 4 widths left out: a fixed width would weigh the moving
/// samples like the static ones while the prediction is still far off.
Eigen::Isometry3d refine_motion(Eigen::Isometry3d T, const std::vector<Eigen::Vector3d>& X,
                                const std::vector<Eigen::Vector2d>& observed, const CameraModel& cam, double huber,
                                int iterations) {
  std::vector<double> norms(X.size());
  if (iterations > 0 && X.size() >= 6) {
    // First the image shift that most samples agree on (the component-wise
    // median residual), taken out as a rotation: a prediction's error is
    // mostly its rotation, and a median is not pulled by the moving minority
    // the way a least-squares step is while every residual is large.
    std::vector<double> ex, ey;
    for (std::size_t k = 0; k < X.size(); ++k) {
      const Eigen::Vector3d p = T * X[k];
      if (p.z() <= 1e-9) continue;
      const Eigen::Vector2d e = cam.project(p) - observed[k];
      ex.push_back(e.x());
      ey.push_back(e.y());
    }
    const double mx = median_of(ex), my = median_of(ey);
    if (std::isfinite(mx) && std::isfinite(my) && std::hypot(mx, my) > huber) {
      // A small rotation w moves a pixel near the centre by (fx w_y, -fy w_x).
      const Eigen::Vector3d w(my / cam.fy, -mx / cam.fx, 0.0);
      Eigen::Isometry3d R = Eigen::Isometry3d::Identity();
      R.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
      T = R * T;
    }
  }
  for (int it = 0; it < iterations; ++it) {
    for (std::size_t k = 0; k < X.size(); ++k) {
      const Eigen::Vector3d p = T * X[k];
      norms[k] = p.z() > 1e-9 ? (cam.project(p) - observed[k]).norm() : std::numeric_limits<double>::infinity();
    }
    const double width = std::max(huber, 1.345 * 1.4826 * median_of(norms));
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    int used = 0;
    for (std::size_t k = 0; k < X.size(); ++k) {
      if (!(norms[k] <= 4 * width)) continue;
      const Eigen::Vector3d p = T * X[k];
      const Eigen::Vector2d e = cam.project(p) - observed[k];
      const double w = norms[k] <= width ? 1.0 : width / norms[k];
      Eigen::Matrix<double, 2, 3> Jp;
      const double iz = 1.0 / p.z();
      Jp << cam.fx * iz, 0, -cam.fx * p.x() * iz * iz, 0, cam.fy * iz, -cam.fy * p.y() * iz * iz;
      Eigen::Matrix<double, 3, 6> Jx;
      Jx << Eigen::Matrix3d::Identity(), -skew(p);
      const Eigen::Matrix<double, 2, 6> J = Jp * Jx;
      A.noalias() += w * J.transpose() * J;
      b.noalias() -= w * J.transpose() * e;
      ++used;
    }
    if (used < 6) break;
    const Eigen::Matrix<double, 6, 1> d = A.ldlt().solve(b);
    if (!d.allFinite()) break;
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    const Eigen::Vector3d w = d.tail<3>();
    if (w.norm() > 0) step.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    step.translation() = d.head<3>();
    T = step * T;
    if (w.norm() < 1e-7 && d.head<3>().norm() < 1e-9) break;
  }
  return T;
}

}  // namespace

FlowResult flow_residuals(const FeatureFilterInput& input, const FlowOptions& options, FlowImageCache* cache) {
  FlowResult result;
  const cv::Mat& cur = input.grey;
  const cv::Mat& prev = input.previous_grey;
  const int step = options.grid_step_px;
  result.cols = input.camera.width / step;
  result.rows = input.camera.height / step;
  const std::size_t n = static_cast<std::size_t>(result.cols) * static_cast<std::size_t>(result.rows);
  result.residual_px.assign(n, kNaN);
  result.moved.assign(n, 0);
  if (cur.empty() || prev.empty() || prev.size() != cur.size() || cur.type() != CV_8UC1 || prev.type() != CV_8UC1 ||
      n == 0)
    return result;
  const CameraModel& cam = input.camera;
  const CameraModel& image_cam = input.image_camera.valid() ? input.image_camera : input.camera;

  std::vector<cv::Point2f> grid;  // undistorted sample positions
  grid.reserve(n);
  for (int r = 0; r < result.rows; ++r)
    for (int c = 0; c < result.cols; ++c)
      grid.emplace_back(static_cast<float>((c + 0.5) * step), static_cast<float>((r + 0.5) * step));
  const std::vector<cv::Point2f> raw = to_image(grid, cam, image_cam);

  // The static scene's motion: the camera's, from the prediction and the previous pose.
  const bool camera_motion = input.has_predicted_pose && input.has_previous_pose;
  std::vector<double> depth;
  Eigen::Isometry3d T_pc = Eigen::Isometry3d::Identity();
  int with_depth = 0;
  if (camera_motion) {
    T_pc = input.T_camera_world_previous * input.T_camera_world_predicted.inverse();
    depth = sample_depths(input, raw, result.cols, result.rows, step, options.depth_search_cells);
    with_depth = static_cast<int>(std::count_if(depth.begin(), depth.end(), [](double d) { return d > 0; }));
  }
  const bool use_motion = camera_motion && with_depth >= options.min_samples;

  // Lucas-Kanade from the current image back to the previous one, started
  // from the predicted position when the motion is known (large motions).
  std::vector<cv::Point2f> raw_prev = raw;
  int flags = cv::OPTFLOW_LK_GET_MIN_EIGENVALS;
  if (use_motion && !has_distortion(image_cam)) {
    for (std::size_t s = 0; s < n; ++s) {
      if (!(depth[s] > 0)) continue;
      const Eigen::Vector3d p = T_pc * cam.unproject(grid[s].x, grid[s].y, depth[s]);
      if (p.z() <= 0) continue;
      const Eigen::Vector2d q = cam.project(p);
      raw_prev[s] = cv::Point2f(static_cast<float>(q.x()), static_cast<float>(q.y()));
    }
    flags |= cv::OPTFLOW_USE_INITIAL_FLOW;
  }
  // The flow is measured on the images scaled by image_scale: a window
  // there covers 1/scale^2 as many level-0 pixels at the same cost.
  const double scale = options.image_scale;
  auto scaled = [scale](const cv::Mat& image) {
    if (scale == 1.0) return image;
    cv::Mat out;
    cv::resize(image, out, cv::Size(), scale, scale, cv::INTER_AREA);
    return out;
  };
  auto pyramid_of = [&](const cv::Mat& image) {
    std::vector<cv::Mat> pyramid;
    cv::buildOpticalFlowPyramid(scaled(image), pyramid, cv::Size(options.window_px, options.window_px),
                                options.pyramid_levels, true);
    return pyramid;
  };
  const std::vector<cv::Mat> cur_pyramid = pyramid_of(cur);
  const bool cached = cache && cache->source.data == prev.data && cache->source.size() == prev.size() &&
                      !cache->pyramid.empty() && cache->scale == scale && cache->window_px == options.window_px &&
                      cache->levels == options.pyramid_levels;
  const std::vector<cv::Mat> prev_pyramid = cached ? cache->pyramid : pyramid_of(prev);
  std::vector<cv::Point2f> lk_from(n), lk_to(n);
  for (std::size_t s = 0; s < n; ++s) {
    lk_from[s] = raw[s] * static_cast<float>(scale);
    lk_to[s] = raw_prev[s] * static_cast<float>(scale);
  }
  std::vector<std::uint8_t> status;
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(
      cur_pyramid, prev_pyramid, lk_from, lk_to, status, err, cv::Size(options.window_px, options.window_px),
      options.pyramid_levels,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, options.max_lk_iterations, 0.01), flags,
      options.min_eigen);
  for (std::size_t s = 0; s < n; ++s) raw_prev[s] = lk_to[s] * static_cast<float>(1.0 / scale);
  if (cache) {
    cache->source = cur;
    cache->pyramid = cur_pyramid;
    cache->scale = scale;
    cache->window_px = options.window_px;
    cache->levels = options.pyramid_levels;
  }
  const std::vector<cv::Point2f> prev_und = to_undistorted(raw_prev, cam, image_cam);

  // Samples a semantic filter suspects stay out of the motion estimate.
  std::vector<std::uint8_t> suspected(n, 0);
  for (std::size_t i = 0; i < input.keypoints.size(); ++i) {
    if (!input.suspected(i)) continue;
    // The samples the verdict would read for this feature: its nearest four.
    const int c0 = static_cast<int>(std::floor(input.keypoints[i].pt.x / step - 0.5));
    const int r0 = static_cast<int>(std::floor(input.keypoints[i].pt.y / step - 0.5));
    for (int r = std::max(0, r0); r <= std::min(result.rows - 1, r0 + 1); ++r)
      for (int c = std::max(0, c0); c <= std::min(result.cols - 1, c0 + 1); ++c)
        suspected[static_cast<std::size_t>(r * result.cols + c)] = 1;
  }
  // A window that reaches past the image's border is partly filled with
  // replicated pixels: its flow is not measured.
  const float margin = static_cast<float>((options.window_px / 2 + 1) / scale);
  auto inside = [&](const cv::Point2f& q) {
    return q.x >= margin && q.y >= margin && q.x < cur.cols - margin && q.y < cur.rows - margin;
  };
  auto measured = [&](std::size_t s) { return status[s] && inside(raw[s]) && inside(raw_prev[s]); };

  std::vector<Eigen::Vector2d> predicted(n, Eigen::Vector2d(kNaN, kNaN));
  if (use_motion) {
    std::vector<Eigen::Vector3d> X;
    std::vector<Eigen::Vector2d> obs;
    for (std::size_t s = 0; s < n; ++s) {
      if (!(depth[s] > 0) || !measured(s) || suspected[s]) continue;
      X.push_back(cam.unproject(grid[s].x, grid[s].y, depth[s]));
      obs.emplace_back(prev_und[s].x, prev_und[s].y);
    }
    if (static_cast<int>(X.size()) >= options.min_samples) {
      T_pc = refine_motion(T_pc, X, obs, cam, options.huber_px, options.refine_iterations);
      result.model = FlowResult::Model::kCameraMotion;
      result.T_previous_current = T_pc;
      for (std::size_t s = 0; s < n; ++s) {
        if (!(depth[s] > 0)) continue;
        const Eigen::Vector3d p = T_pc * cam.unproject(grid[s].x, grid[s].y, depth[s]);
        if (p.z() > 0) predicted[s] = cam.project(p);
      }
    }
  }
  if (result.model == FlowResult::Model::kNone) {
    std::vector<cv::Point2f> from, to;
    for (std::size_t s = 0; s < n; ++s)
      if (measured(s) && !suspected[s]) {
        from.push_back(grid[s]);
        to.push_back(prev_und[s]);
      }
    if (static_cast<int>(from.size()) < options.min_samples) return result;
    const cv::Mat H = cv::findHomography(from, to, cv::RANSAC, options.ransac_threshold_px, cv::noArray(), 2000, 0.995);
    if (H.empty()) return result;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) result.H(r, c) = H.at<double>(r, c);
    result.model = FlowResult::Model::kHomography;
    for (std::size_t s = 0; s < n; ++s) {
      const Eigen::Vector3d q = result.H * Eigen::Vector3d(grid[s].x, grid[s].y, 1.0);
      if (q.z() != 0) predicted[s] = q.hnormalized();
    }
  }

  std::vector<double> static_residuals;
  for (std::size_t s = 0; s < n; ++s) {
    if (!measured(s) || !predicted[s].allFinite()) continue;
    const double e = (predicted[s] - Eigen::Vector2d(prev_und[s].x, prev_und[s].y)).norm();
    result.residual_px[s] = e;
    ++result.measured;
    if (!suspected[s]) static_residuals.push_back(e);
  }
  if (result.measured < options.min_samples || static_residuals.empty()) {
    result.model = FlowResult::Model::kNone;
    result.residual_px.assign(n, kNaN);
    result.measured = 0;
    return result;
  }
  result.sigma_px = 1.4826 * median_of(static_residuals);
  result.bound_px = std::max(options.threshold_px, options.sigmas * result.sigma_px);
  for (std::size_t s = 0; s < n; ++s)
    if (result.residual_px[s] > result.bound_px) {
      result.moved[s] = 1;
      ++result.moved_samples;
    }
  return result;
}

FlowFilter::FlowFilter(const FlowOptions& options) : options_(options) {
  if (std::string e = options_.validate(); !e.empty()) throw std::invalid_argument("flow filter: " + e);
}

namespace {
FlowOptions options_from(const Params& p) {
  FlowOptions o;
  o.grid_step_px = static_cast<int>(p.integer("grid_step_px"));
  o.window_px = static_cast<int>(p.integer("window_px"));
  o.pyramid_levels = static_cast<int>(p.integer("pyramid_levels"));
  o.image_scale = p.real("image_scale");
  o.max_lk_iterations = static_cast<int>(p.integer("max_lk_iterations"));
  o.min_eigen = p.real("min_eigen");
  o.threshold_px = p.real("threshold_px");
  o.sigmas = p.real("sigmas");
  o.huber_px = p.real("huber_px");
  o.refine_iterations = static_cast<int>(p.integer("refine_iterations"));
  o.ransac_threshold_px = p.real("ransac_threshold_px");
  o.min_samples = static_cast<int>(p.integer("min_samples"));
  o.depth_search_cells = static_cast<int>(p.integer("depth_search_cells"));
  o.min_moved_share = p.real("min_moved_share");
  return o;
}
}  // namespace

FlowFilter::FlowFilter(const Params& params) : FlowFilter(options_from(params)) {}

FeatureFilterInfo FlowFilter::info() {
  const FlowOptions d;
  FeatureFilterInfo info;
  info.name = "flow";
  info.summary =
      "features where semi-dense optical flow departs from the flow the camera's motion and the map's depth imply "
      "(no labels needed)";
  info.params = {
      ParamSpec::integer("grid_step_px", d.grid_step_px).range(4, 64).help("spacing of the flow samples (pixels)"),
      ParamSpec::real("image_scale", d.image_scale)
          .range(0.125, 1)
          .help("the flow is measured on the images scaled by this (window and levels apply there)"),
      ParamSpec::integer("window_px", d.window_px)
          .range(5, 61)
          .help("Lucas-Kanade window side (pixels of the scaled image)"),
      ParamSpec::integer("pyramid_levels", d.pyramid_levels)
          .range(0, 6)
          .help("Lucas-Kanade pyramid levels above the scaled image"),
      ParamSpec::integer("max_lk_iterations", d.max_lk_iterations)
          .range(1, 100)
          .help("Lucas-Kanade iterations per level"),
      ParamSpec::real("min_eigen", d.min_eigen)
          .greater_than(0)
          .help("smallest eigenvalue of a sample window's gradient matrix (per pixel) for a flow to be measured"),
      ParamSpec::real("threshold_px", d.threshold_px)
          .greater_than(0)
          .unit("px")
          .help("a sample moved when its flow is farther than this from the static scene's"),
      ParamSpec::real("sigmas", d.sigmas)
          .min(0)
          .help("... and farther than this many robust noise sigmas of the static samples"),
      ParamSpec::real("huber_px", d.huber_px).greater_than(0).unit("px").help("Huber width of the motion refinement"),
      ParamSpec::integer("refine_iterations", d.refine_iterations)
          .range(0, 50)
          .help("Gauss-Newton steps refining the predicted camera motion on the samples"),
      ParamSpec::real("ransac_threshold_px", d.ransac_threshold_px)
          .greater_than(0)
          .unit("px")
          .help("inlier distance of the homography used without a camera motion"),
      ParamSpec::integer("min_samples", d.min_samples).min(8).help("measured samples needed for a verdict"),
      ParamSpec::integer("depth_search_cells", d.depth_search_cells)
          .range(1, 64)
          .help("grid cells searched for map points giving a sample's depth (monocular, stereo)"),
      ParamSpec::real("min_moved_share", d.min_moved_share)
          .greater_than(0)
          .max(1)
          .help("share of the measured samples around a feature that must have moved for it to be dynamic"),
  };
  info.make = [](const Params& p) -> std::unique_ptr<FeatureFilter> { return std::make_unique<FlowFilter>(p); };
  info.evidence = FeatureEvidence::kGeometric;
  info.reads_previous = true;  // the previous image; not the feature matches
  return info;
}

void FlowFilter::evaluate(const FeatureFilterInput& input, FeatureFilterVerdict& verdict) {
  require_consistent(input, "flow");
  verdict.reset(input.keypoints.size());
  last_ = flow_residuals(input, options_, &cache_);
  if (last_.model == FlowResult::Model::kNone) return;
  const double step = options_.grid_step_px;
  for (std::size_t i = 0; i < input.keypoints.size(); ++i) {
    const cv::Point2f& p = input.keypoints[i].pt;
    const int c0 = static_cast<int>(std::floor(p.x / step - 0.5)), r0 = static_cast<int>(std::floor(p.y / step - 0.5));
    int measured = 0, moved = 0;
    for (int r = r0; r <= r0 + 1; ++r)
      for (int c = c0; c <= c0 + 1; ++c) {
        if (c < 0 || r < 0 || c >= last_.cols || r >= last_.rows) continue;
        const std::size_t s = static_cast<std::size_t>(r * last_.cols + c);
        if (std::isnan(last_.residual_px[s])) continue;
        ++measured;
        moved += last_.moved[s];
      }
    if (measured == 0) continue;
    verdict.tested[i] = 1;
    if (moved > 0 && moved >= options_.min_moved_share * measured) verdict.dynamic[i] = 1;
  }
}

}  // namespace mspipe::slam
