#include "dynamic/robust_pose.hpp"

#include "dynamic/verdict_filter.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <vector>

#include <opencv2/calib3d.hpp>

namespace mspipe::slam {

PoseSource parse_pose_source(const std::string& text) {
  if (text == "pnp") return PoseSource::kPnp;
  if (text == "predicted") return PoseSource::kPredicted;
  if (text == "auto") return PoseSource::kAuto;
  throw std::invalid_argument("pose source '" + text + "' is not one of: pnp, predicted, auto");
}

std::string RobustPoseOptions::validate() const {
  if (min_matches < 6) return "min_matches = " + std::to_string(min_matches) + " is below the minimum 6";
  if (iterations < 1) return "iterations = " + std::to_string(iterations) + " is below the minimum 1";
  if (!(ransac_threshold_px > 0)) return "ransac_threshold_px = " + format_option(ransac_threshold_px) + " must be > 0";
  if (!(refine_threshold_px > 0 && refine_threshold_px <= ransac_threshold_px))
    return "refine_threshold_px = " + format_option(refine_threshold_px) +
           " is outside (0, ransac_threshold_px = " + format_option(ransac_threshold_px) + "]";
  if (!(scale_factor >= 1)) return "scale_factor = " + format_option(scale_factor) + " is below the minimum 1";
  if (!(confidence > 0 && confidence < 1)) return "confidence = " + format_option(confidence) + " must be in (0, 1)";
  if (!(prediction_inlier_ratio > 0.5 && prediction_inlier_ratio <= 1))
    return "prediction_inlier_ratio = " + format_option(prediction_inlier_ratio) + " is outside (0.5, 1]";
  return {};
}

namespace {

// The map-point matches the pose is estimated from: suspected dynamic ones are left out.
bool estimates_from(const FeatureFilterInput& input, std::size_t i) {
  return input.has_map_point[i] && !input.suspected(i);
}

Eigen::Isometry3d to_isometry(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = R.at<double>(r, c);
    T.translation()(r) = tvec.at<double>(r);
  }
  return T;
}

// Gauss-Newton on the reprojection error of the `inliers`, pose increments
// exp(delta) T with delta = (rotation, translation): a few iterations from
// the RANSAC pose (OpenCV's solvePnPRefineLM took most of the filter's time).
void refine_pose(const std::vector<Eigen::Vector3d>& X, const std::vector<Eigen::Vector2d>& x,
                 const std::vector<int>& inliers, const CameraModel& cam, Eigen::Isometry3d& T) {
  for (int iteration = 0; iteration < 6; ++iteration) {
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    for (int i : inliers) {
      const Eigen::Vector3d p = T * X[static_cast<std::size_t>(i)];
      if (p.z() <= 0) continue;
      const double iz = 1.0 / p.z();
      const Eigen::Vector2d r = cam.project(p) - x[static_cast<std::size_t>(i)];
      Eigen::Matrix<double, 2, 3> Jp;
      Jp << cam.fx * iz, 0, -cam.fx * p.x() * iz * iz, 0, cam.fy * iz, -cam.fy * p.y() * iz * iz;
      Eigen::Matrix<double, 3, 6> Jd;
      Jd << 0, p.z(), -p.y(), 1, 0, 0,  //
          -p.z(), 0, p.x(), 0, 1, 0,    //
          p.y(), -p.x(), 0, 0, 0, 1;    // d(p)/d(rotation, translation) = [-[p]x | I]
      const Eigen::Matrix<double, 2, 6> J = Jp * Jd;
      H.noalias() += J.transpose() * J;
      g.noalias() += J.transpose() * r;
    }
    const Eigen::Matrix<double, 6, 1> delta = -H.ldlt().solve(g);
    if (!delta.allFinite()) return;
    const Eigen::Vector3d w = delta.head<3>();
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    if (w.norm() > 0) step.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    step.translation() = delta.tail<3>();
    T = step * T;
    // Converged: 1e-8 rad (and m) moves a point by well under 1e-3 px at
    // endoscopic focal lengths and depths; Gauss-Newton gets there in 2-3
    // steps from a pose within a few px.
    if (delta.norm() < 1e-8) return;
  }
}

// The matches within `threshold` px (times their octave factor when `scaled`) under T.
void select_inliers(const std::vector<Eigen::Vector3d>& X, const std::vector<Eigen::Vector2d>& x,
                    const std::vector<double>& scale, const CameraModel& cam, const Eigen::Isometry3d& T,
                    double threshold, bool scaled, std::vector<int>& inliers) {
  inliers.clear();
  for (std::size_t i = 0; i < X.size(); ++i) {
    const Eigen::Vector3d pc = T * X[i];
    const double t = scaled ? threshold * scale[i] : threshold;
    if (pc.z() > 0 && (cam.project(pc) - x[i]).squaredNorm() <= t * t) inliers.push_back(static_cast<int>(i));
  }
}

bool solve_pnp(const FeatureFilterInput& input, const RobustPoseOptions& options, RobustPose& out) {
  std::vector<Eigen::Vector3d> X;
  std::vector<Eigen::Vector2d> x;
  std::vector<double> scale;  // per match: the octave's threshold factor
  for (std::size_t i = 0; i < input.keypoints.size(); ++i) {
    if (!estimates_from(input, i)) continue;
    X.push_back(input.map_point_world[i]);
    x.emplace_back(input.keypoints[i].pt.x, input.keypoints[i].pt.y);
    scale.push_back(octave_scale(input.keypoints[i], options.scale_factor));
  }
  out.matches = static_cast<int>(X.size());
  if (out.matches < options.min_matches) return false;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  std::vector<int> inliers;
  // A prediction with a majority consensus at RANSAC's threshold: start there.
  if (input.has_predicted_pose) {
    select_inliers(X, x, scale, input.camera, input.T_camera_world_predicted, options.ransac_threshold_px, false,
                   inliers);
    const double needed = std::max<double>(options.min_matches, options.prediction_inlier_ratio * out.matches);
    out.pnp_from_prediction = static_cast<double>(inliers.size()) >= needed;
    if (out.pnp_from_prediction) T = input.T_camera_world_predicted;
  }
  if (!out.pnp_from_prediction) {
    std::vector<cv::Point3d> object(X.size());
    std::vector<cv::Point2d> image(X.size());
    for (std::size_t i = 0; i < X.size(); ++i) {
      object[i] = {X[i].x(), X[i].y(), X[i].z()};
      image[i] = {x[i].x(), x[i].y()};
    }
    const Eigen::Matrix3d Ke = input.camera.K();
    const cv::Matx33d K(Ke(0, 0), Ke(0, 1), Ke(0, 2), Ke(1, 0), Ke(1, 1), Ke(1, 2), Ke(2, 0), Ke(2, 1), Ke(2, 2));
    cv::Mat rvec, tvec;
    // EPnP on minimal sets (OpenCV's RANSAC is seeded: deterministic), then
    // Gauss-Newton on the inliers.
    if (!cv::solvePnPRansac(object, image, K, cv::noArray(), rvec, tvec, false, options.iterations,
                            static_cast<float>(options.ransac_threshold_px), options.confidence, inliers,
                            cv::SOLVEPNP_EPNP) ||
        static_cast<int>(inliers.size()) < options.min_matches)
      return false;
    T = to_isometry(rvec, tvec);
  }
  // Refine, re-select the inliers with a falling threshold, and again.
  const double thresholds[] = {0.5 * (options.ransac_threshold_px + options.refine_threshold_px),
                               options.refine_threshold_px};
  refine_pose(X, x, inliers, input.camera, T);
  for (double threshold : thresholds) {
    select_inliers(X, x, scale, input.camera, T, threshold, true, inliers);
    if (static_cast<int>(inliers.size()) < options.min_matches) return false;
    refine_pose(X, x, inliers, input.camera, T);
  }
  out.T_camera_world = T;
  out.inliers = static_cast<int>(inliers.size());
  out.source = "pnp";
  out.valid = true;
  return true;
}

double median_error(const FeatureFilterInput& input, const Eigen::Isometry3d& T_cw) {
  std::vector<double> e;
  for (std::size_t i = 0; i < input.keypoints.size(); ++i) {
    if (!estimates_from(input, i)) continue;
    const Eigen::Vector3d pc = T_cw * input.map_point_world[i];
    if (pc.z() <= 0) continue;
    e.push_back((input.camera.project(pc) - Eigen::Vector2d(input.keypoints[i].pt.x, input.keypoints[i].pt.y)).norm());
  }
  if (e.empty()) return std::numeric_limits<double>::infinity();
  std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2), e.end());
  return e[e.size() / 2];
}

}  // namespace

namespace {

RobustPose compute_robust_pose(const FeatureFilterInput& input, const RobustPoseOptions& options) {
  RobustPose out;
  const bool pnp = options.source != PoseSource::kPredicted && solve_pnp(input, options, out);
  const bool predicted_allowed = options.source != PoseSource::kPnp && input.has_predicted_pose;
  if (pnp) out.median_error_px = median_error(input, out.T_camera_world);
  if (predicted_allowed) {
    const double predicted_error = median_error(input, input.T_camera_world_predicted);
    if (!pnp || options.source == PoseSource::kPredicted || predicted_error <= 1.25 * out.median_error_px + 0.1) {
      out.valid = true;
      out.T_camera_world = input.T_camera_world_predicted;
      out.source = "predicted";
      out.inliers = 0;
      out.median_error_px = predicted_error;
    }
  }
  return out;
}

// Exactly what robust_pose() reads, copied: filters of one stack (reprojection,
// appearance) ask for the same frame's pose, and a stored answer is reused only
// for an input equal in every field it depends on, so the cache can never
// answer for another frame.
struct PoseQuery {
  RobustPoseOptions options;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::vector<Eigen::Vector3f> pixels;  // x, y, octave of the keypoints with a map point
  std::vector<std::uint32_t> index;     // their keypoint indices
  std::vector<Eigen::Vector3d> points;  // their map points
  std::size_t keypoints = 0;
  bool has_predicted = false;
  Eigen::Matrix4d predicted = Eigen::Matrix4d::Zero();

  void assign(const FeatureFilterInput& input, const RobustPoseOptions& o) {
    options = o;
    fx = input.camera.fx, fy = input.camera.fy, cx = input.camera.cx, cy = input.camera.cy;
    keypoints = input.keypoints.size();
    pixels.clear();
    index.clear();
    points.clear();
    for (std::size_t i = 0; i < input.keypoints.size(); ++i) {
      if (!estimates_from(input, i)) continue;
      const cv::KeyPoint& k = input.keypoints[i];
      pixels.emplace_back(k.pt.x, k.pt.y, static_cast<float>(k.octave));
      index.push_back(static_cast<std::uint32_t>(i));
      points.push_back(input.map_point_world[i]);
    }
    has_predicted = input.has_predicted_pose;
    predicted = has_predicted ? input.T_camera_world_predicted.matrix() : Eigen::Matrix4d::Zero();
  }
  bool same_options(const RobustPoseOptions& o) const {
    return o.source == options.source && o.min_matches == options.min_matches && o.iterations == options.iterations &&
           o.ransac_threshold_px == options.ransac_threshold_px &&
           o.refine_threshold_px == options.refine_threshold_px && o.scale_factor == options.scale_factor &&
           o.confidence == options.confidence && o.prediction_inlier_ratio == options.prediction_inlier_ratio;
  }
  bool matches(const FeatureFilterInput& input, const RobustPoseOptions& o) const {
    if (!same_options(o) || input.keypoints.size() != keypoints || input.camera.fx != fx || input.camera.fy != fy ||
        input.camera.cx != cx || input.camera.cy != cy || input.has_predicted_pose != has_predicted)
      return false;
    if (has_predicted && input.T_camera_world_predicted.matrix() != predicted) return false;
    std::size_t j = 0;
    for (std::size_t i = 0; i < input.keypoints.size(); ++i) {
      if (!estimates_from(input, i)) continue;
      if (j >= index.size() || index[j] != i) return false;
      const cv::KeyPoint& k = input.keypoints[i];
      if (pixels[j] != Eigen::Vector3f(k.pt.x, k.pt.y, static_cast<float>(k.octave)) ||
          points[j] != input.map_point_world[i])
        return false;
      ++j;
    }
    return j == index.size();
  }
};

}  // namespace

RobustPose robust_pose(const FeatureFilterInput& input, const RobustPoseOptions& options) {
  if (input.has_map_point.size() != input.keypoints.size() || input.map_point_world.size() != input.keypoints.size())
    return compute_robust_pose(input, options);  // let the solver report the inconsistency as before
  if (!input.suspected_dynamic.empty()) {
    int usable = 0;
    for (std::size_t i = 0; i < input.keypoints.size(); ++i) usable += estimates_from(input, i) ? 1 : 0;
    if (usable < options.min_matches) {  // the suspicion leaves too little: every match (rare, so a copy)
      FeatureFilterInput all = input;
      all.suspected_dynamic.clear();
      return robust_pose(all, options);
    }
  }
  thread_local PoseQuery last_query;
  thread_local RobustPose last_pose;
  thread_local bool cached = false;
  if (cached && last_query.matches(input, options)) return last_pose;
  last_pose = compute_robust_pose(input, options);
  cached = false;
  last_query.assign(input, options);
  cached = true;
  return last_pose;
}

}  // namespace mspipe::slam
