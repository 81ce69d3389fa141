#include "synthetic_filter_input.hpp"

#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <random>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

namespace mspipe::slam::testing {

Eigen::Isometry3d instrument_frame(const synthetic::Instruments& instruments, int i, double t) {
  const Eigen::Vector3d trocar = instruments.path(i).trocar;
  const Eigen::Vector3d d = (instruments.tip(i, t) - trocar).normalized();
  // The renderer's own cross-section basis (instruments.cpp), so that the
  // frame turns exactly as the rendered shaft does.
  const Eigen::Vector3d ref = std::abs(d.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d e1 = d.cross(ref).normalized();
  const Eigen::Vector3d e2 = d.cross(e1);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = e1;
  T.linear().col(1) = e2;
  T.linear().col(2) = d;
  T.translation() = trocar;
  return T;
}

namespace {

// Depth at a sub-pixel position: bilinear where the four neighbours agree
// within 1 mm, else the nearest pixel (across a depth edge). 0 when invalid.
double depth_at(const cv::Mat& depth, double u, double v) {
  const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= depth.cols || y0 + 1 >= depth.rows) return 0.0;
  const double d00 = depth.at<float>(y0, x0), d10 = depth.at<float>(y0, x0 + 1);
  const double d01 = depth.at<float>(y0 + 1, x0), d11 = depth.at<float>(y0 + 1, x0 + 1);
  const double lo = std::min({d00, d10, d01, d11}), hi = std::max({d00, d10, d01, d11});
  if (!(lo > 0)) return 0.0;
  if (hi - lo > 0.001) {
    const int x = static_cast<int>(std::lround(u)), y = static_cast<int>(std::lround(v));
    const double d = depth.at<float>(y, x);
    return d > 0 ? d : 0.0;
  }
  const double fx = u - x0, fy = v - y0;
  return (1 - fy) * ((1 - fx) * d00 + fx * d10) + fy * ((1 - fx) * d01 + fx * d11);
}

// Whether world point X is the surface seen at its projection from camera T_cw.
bool visible(const CameraModel& cam, const cv::Mat& depth, const Eigen::Isometry3d& T_cw, const Eigen::Vector3d& X,
             Eigen::Vector2d& uv) {
  const Eigen::Vector3d pc = T_cw * X;
  if (pc.z() <= 0.002) return false;
  uv = cam.project(pc);
  if (uv.x() < 1 || uv.y() < 1 || uv.x() > cam.width - 2 || uv.y() > cam.height - 2) return false;
  const double d = depth_at(depth, uv.x(), uv.y());
  return d > 0 && std::abs(d - pc.z()) < 0.002;
}

}  // namespace

std::unique_ptr<SyntheticPair> make_synthetic_pair(const synthetic::SyntheticEndoscope& gen,
                                                   const SyntheticPairOptions& o) {
  auto pair = std::make_unique<SyntheticPair>();
  const std::uint64_t k = o.frame, kp = o.frame - static_cast<std::uint64_t>(o.gap);
  pair->current = gen.render(k);
  pair->previous = gen.render(kp);
  const CameraModel& cam = gen.camera();
  const double t = gen.timestamp(k), t_prev = gen.timestamp(kp);
  const Eigen::Isometry3d T_cw = gen.groundtruth_pose(k).inverse();
  const Eigen::Isometry3d T_cw_prev = gen.groundtruth_pose(kp).inverse();
  pair->T_camera_world_truth = T_cw;

  FeatureFilterInput& in = pair->input;
  in.frame = &pair->current.frame;
  in.camera = cam;
  cv::cvtColor(pair->current.frame.image, in.grey, cv::COLOR_BGR2GRAY);
  cv::cvtColor(pair->previous.frame.image, in.previous_grey, cv::COLOR_BGR2GRAY);
  cv::Ptr<cv::ORB> orb = cv::ORB::create(o.features);
  orb->detect(in.grey, in.keypoints);
  in.resize_to_keypoints();
  pair->truth.assign(in.keypoints.size(), kUnknown);
  pair->motion_px.assign(in.keypoints.size(), std::numeric_limits<double>::quiet_NaN());
  pair->epipolar_motion_px = pair->motion_px;
  // The true fundamental matrix, x_cur^T F x_prev = 0: F = K^-T [t]x R K^-1 with (R, t) = T_cur_prev.
  const Eigen::Isometry3d T_cur_prev = T_cw * T_cw_prev.inverse();
  Eigen::Matrix3d tx;
  const Eigen::Vector3d tt = T_cur_prev.translation();
  tx << 0, -tt.z(), tt.y(), tt.z(), 0, -tt.x(), -tt.y(), tt.x(), 0;
  const Eigen::Matrix3d Kinv = cam.K().inverse();
  const Eigen::Matrix3d F_true = Kinv.transpose() * tx * T_cur_prev.linear() * Kinv;

  // Constant-velocity prediction, as a tracker's motion model gives it.
  const Eigen::Isometry3d T_cw_prev2 = gen.groundtruth_pose(kp - static_cast<std::uint64_t>(o.gap)).inverse();
  in.has_predicted_pose = true;
  in.T_camera_world_predicted = (T_cw_prev * T_cw_prev2.inverse()) * T_cw_prev;
  in.has_previous_pose = true;
  in.T_camera_world_previous = T_cw_prev;
  for (int back : o.references) {
    const std::uint64_t kr = o.frame - static_cast<std::uint64_t>(back);
    FeatureFilterReference ref;
    if (kr == kp) {
      ref.image = in.previous_grey;
    } else {
      cv::cvtColor(gen.render(kr).frame.image, ref.image, cv::COLOR_BGR2GRAY);
    }
    ref.T_camera_world = gen.groundtruth_pose(kr).inverse();
    ref.timestamp = gen.timestamp(kr);
    in.references.push_back(ref);
  }

  const cv::Mat& mask = pair->current.frame.mask;
  cv::Mat near_mask;
  const int r = o.ambiguous_px;
  cv::dilate(mask, near_mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> pixel_noise(0.0, o.match_noise_px), depth_noise(0.0, o.map_depth_noise);
  const synthetic::Instruments& tools = gen.instruments();
  for (std::size_t i = 0; i < in.keypoints.size(); ++i) {
    const double u = in.keypoints[i].pt.x, v = in.keypoints[i].pt.y;
    const int x = static_cast<int>(std::lround(u)), y = static_cast<int>(std::lround(v));
    const bool on_tool = mask.at<std::uint8_t>(y, x) != 0;
    pair->truth[i] = on_tool ? kDynamic : near_mask.at<std::uint8_t>(y, x) ? kUnknown : kStatic;
    const double d = depth_at(pair->current.frame.depth, u, v);
    if (!(d > 0)) continue;
    const Eigen::Vector3d X = T_cw.inverse() * cam.unproject(u, v, d);
    Eigen::Vector3d X_prev = X;
    if (on_tool) {
      // The shaft nearest to the point carries it.
      int best = -1;
      double best_dist = 1e9;
      for (int j = 0; j < tools.count(); ++j) {
        const Eigen::Vector3d a = tools.path(j).trocar, b = tools.tip(j, t);
        const double s = std::clamp((X - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
        const double dist = (X - (a + s * (b - a))).norm();
        if (dist < best_dist) {
          best_dist = dist;
          best = j;
        }
      }
      if (best < 0 || best_dist > synthetic::Instruments::kShaftRadius + 0.004) {
        pair->truth[i] = kUnknown;  // not on a shaft or jaw: the motion is unknown
        continue;
      }
      X_prev = instrument_frame(tools, best, t_prev) * (instrument_frame(tools, best, t).inverse() * X);
    }
    Eigen::Vector2d uv_prev;
    if (!visible(cam, pair->previous.frame.depth, T_cw_prev, X_prev, uv_prev)) continue;
    in.has_previous[i] = true;
    in.previous_pixel[i] = uv_prev + Eigen::Vector2d(pixel_noise(rng), pixel_noise(rng));
    in.has_map_point[i] = true;
    const double z_prev = (T_cw_prev * X_prev).z() * (1.0 + depth_noise(rng));
    in.map_point_world[i] =
        T_cw_prev.inverse() * cam.unproject(in.previous_pixel[i].x(), in.previous_pixel[i].y(), z_prev);
    in.map_point_id[i] = i;
    pair->motion_px[i] = (cam.project(T_cw * X_prev) - Eigen::Vector2d(u, v)).norm();
    const Eigen::Vector3d l = F_true * uv_prev.homogeneous();
    pair->epipolar_motion_px[i] = std::abs(Eigen::Vector2d(u, v).homogeneous().dot(l)) / std::hypot(l.x(), l.y());
  }
  return pair;
}

const std::vector<std::unique_ptr<SyntheticPair>>& shared_pairs(int gap) {
  static std::map<int, std::vector<std::unique_ptr<SyntheticPair>>> cache;
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  auto& pairs = cache[gap];
  if (pairs.empty()) {
    synthetic::SyntheticEndoscopeOptions so = synthetic::SyntheticEndoscopeOptions::ideal();
    so.instruments = 2;
    const synthetic::SyntheticEndoscope gen(so);
    for (std::uint64_t frame : {40u, 100u, 160u}) {
      SyntheticPairOptions po;
      po.frame = frame;
      po.gap = gap;
      po.references = {gap};
      pairs.push_back(make_synthetic_pair(gen, po));
    }
  }
  return pairs;
}

RejectionStats rejection_stats(const std::vector<int>& truth, const std::vector<std::uint8_t>& dynamic,
                               const std::vector<std::uint8_t>* tested) {
  RejectionStats s;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (tested != nullptr && !(*tested)[i]) continue;
    if (truth[i] == kDynamic) {
      ++s.dynamic;
      if (dynamic[i]) ++s.dynamic_rejected;
    } else if (truth[i] == kStatic) {
      ++s.statics;
      if (dynamic[i]) ++s.static_rejected;
    }
  }
  return s;
}

}  // namespace mspipe::slam::testing
