// Known-answer tests of the flow filter: a textured plane seen by a camera
// whose motion is known, with an "instrument" (a patch of its own texture)
// that moves on its own between the two images; then the synthetic scene's
// instruments against the generator's ground truth.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "dynamic/filter_catalog.hpp"
#include "dynamic/flow_filter.hpp"
#include "synthetic_filter_input.hpp"
#include "tests/pinhole_test_camera.hpp"

namespace mspipe::slam {
namespace {

cv::Mat noise_texture(int size, std::uint64_t seed, double blur) {
  cv::Mat t(size, size, CV_32FC1);
  cv::RNG rng(seed);
  rng.fill(t, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::GaussianBlur(t, t, cv::Size(0, 0), blur);
  cv::normalize(t, t, 20, 235, cv::NORM_MINMAX);
  return t;
}

struct PlaneScene {
  CameraModel camera;        ///< undistorted pinhole
  CameraModel image_camera;  ///< the images' model (distortion or none)
  Eigen::Isometry3d T_cw_previous = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_cw_current = Eigen::Isometry3d::Identity();
  double plane_z = 0.1;                     ///< world plane z = plane_z (m), facing the previous camera
  cv::Rect instrument{200, 120, 260, 260};  ///< in the current image (undistorted pixels); 22 % of the view
  cv::Point2f instrument_shift{9, -6};      ///< where its content was in the previous image, relative to now (px)
  cv::Mat tissue, tool;
  Frame frame;  ///< the current image with the depth image (RGB-D case)
  cv::Mat current, previous;
};

/// Renders the plane (and the patch) into a camera: each image pixel's ray meets the plane.
cv::Mat render(const PlaneScene& s, const Eigen::Isometry3d& T_cw, const cv::Point2f& tool_offset, cv::Mat* depth) {
  const int w = s.camera.width, h = s.camera.height;
  std::vector<cv::Point2f> raw;
  raw.reserve(static_cast<std::size_t>(w * h));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) raw.emplace_back(static_cast<float>(x), static_cast<float>(y));
  std::vector<cv::Point2f> und = raw;
  if (s.image_camera.distortion_model != CameraModel::Distortion::kNone) {
    const cv::Matx33d K(s.image_camera.fx, 0, s.image_camera.cx, 0, s.image_camera.fy, s.image_camera.cy, 0, 0, 1);
    const cv::Matx33d P(s.camera.fx, 0, s.camera.cx, 0, s.camera.fy, s.camera.cy, 0, 0, 1);
    cv::undistortPoints(raw, und, K, s.image_camera.distortion, cv::noArray(), P);
  }
  cv::Mat mx(h, w, CV_32FC1), my(h, w, CV_32FC1);
  if (depth) depth->create(h, w, CV_32FC1);
  const Eigen::Isometry3d T_wc = T_cw.inverse();
  const double texels_per_m = 4000;  // 0.25 mm texels
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const cv::Point2f u = und[static_cast<std::size_t>(y * w + x)];
      const Eigen::Vector3d ray = T_wc.linear() * s.camera.unproject(u.x, u.y, 1.0);
      const double lambda = (s.plane_z - T_wc.translation().z()) / ray.z();
      const Eigen::Vector3d X = T_wc.translation() + lambda * ray;
      mx.at<float>(y, x) = static_cast<float>(X.x() * texels_per_m + s.tissue.cols / 2.0);
      my.at<float>(y, x) = static_cast<float>(X.y() * texels_per_m + s.tissue.rows / 2.0);
      if (depth) depth->at<float>(y, x) = static_cast<float>((T_cw * X).z());
    }
  cv::Mat img;
  cv::remap(s.tissue, img, mx, my, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  // The instrument: its own texture, fixed to the (undistorted) image, offset by tool_offset.
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const cv::Point2f u = und[static_cast<std::size_t>(y * w + x)] - tool_offset;
      if (!s.instrument.contains(cv::Point(cvRound(u.x), cvRound(u.y)))) continue;
      cv::Mat px;
      cv::getRectSubPix(s.tool, cv::Size(1, 1), u, px);
      img.at<float>(y, x) = px.at<float>(0, 0);
      if (depth) depth->at<float>(y, x) = static_cast<float>(0.6 * s.plane_z);
    }
  cv::Mat out;
  img.convertTo(out, CV_8UC1);
  return out;
}

PlaneScene make_plane_scene(bool distorted) {
  PlaneScene s;
  s.camera = testing::pinhole_test_model();
  s.image_camera = s.camera;
  if (distorted) {
    s.image_camera.distortion_model = CameraModel::Distortion::kRadialTangential;
    s.image_camera.distortion = {-0.2, 0.05, 0.0005, -0.0003, 0.0};
  }
  // The camera turns 0.6 deg about y and moves 1.5 mm sideways and 1 mm forwards: 4-8 px of flow.
  Eigen::Isometry3d T_prev_cur = Eigen::Isometry3d::Identity();
  T_prev_cur.linear() = Eigen::AngleAxisd(0.6 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T_prev_cur.translation() = Eigen::Vector3d(0.0015, 0.0005, 0.001);
  s.T_cw_current = T_prev_cur.inverse();
  s.tissue = noise_texture(2048, 11, 2.0);
  s.tool = noise_texture(640, 12, 1.5);
  cv::Mat depth;
  s.current = render(s, s.T_cw_current, {0, 0}, &depth);
  s.previous = render(s, s.T_cw_previous, s.instrument_shift, nullptr);
  s.frame.image = s.current;
  s.frame.depth = depth;
  return s;
}

/// Keypoints on a regular grid (undistorted pixels), truth 1 inside the
/// instrument and 0 outside, unknown within `margin` of its border: a
/// feature reads samples up to a grid step away (16 px), whose windows reach
/// 9 px further (a 9 px window at half scale).
FeatureFilterInput plane_input(const PlaneScene& s, bool with_depth_image, bool with_poses, std::vector<int>& truth) {
  FeatureFilterInput in;
  in.frame = with_depth_image ? &s.frame : nullptr;
  in.grey = s.current;
  in.previous_grey = s.previous;
  in.camera = s.camera;
  in.image_camera = s.image_camera;
  const double margin = 26;
  for (int y = 20; y < s.camera.height - 20; y += 16)
    for (int x = 20; x < s.camera.width - 20; x += 16) {
      in.keypoints.emplace_back(static_cast<float>(x), static_cast<float>(y), 31.f);
      const cv::Rect2d inner(s.instrument.x + margin, s.instrument.y + margin, s.instrument.width - 2 * margin,
                             s.instrument.height - 2 * margin);
      const cv::Rect2d outer(s.instrument.x - margin, s.instrument.y - margin, s.instrument.width + 2 * margin,
                             s.instrument.height + 2 * margin);
      truth.push_back(inner.contains({double(x), double(y)}) ? 1 : outer.contains({double(x), double(y)}) ? -1 : 0);
    }
  in.resize_to_keypoints();
  if (with_poses) {
    in.has_previous_pose = true;
    in.T_camera_world_previous = s.T_cw_previous;
    // The prediction is off by 0.3 deg and 0.5 mm: the refinement on the samples must absorb it.
    Eigen::Isometry3d err = Eigen::Isometry3d::Identity();
    err.linear() = Eigen::AngleAxisd(0.3 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
    err.translation() = Eigen::Vector3d(0.0005, 0, 0);
    in.has_predicted_pose = true;
    in.T_camera_world_predicted = err * s.T_cw_current;
    // Map points on the tissue only (where the tracker would have them), for the depth without a depth image.
    const Eigen::Isometry3d T_wc = s.T_cw_current.inverse();
    for (std::size_t i = 0; i < in.keypoints.size(); ++i) {
      if (truth[i] != 0) continue;
      const Eigen::Vector3d ray = T_wc.linear() * s.camera.unproject(in.keypoints[i].pt.x, in.keypoints[i].pt.y, 1);
      const double lambda = (s.plane_z - T_wc.translation().z()) / ray.z();
      in.has_map_point[i] = true;
      in.map_point_world[i] = T_wc.translation() + lambda * ray;
      in.map_point_id[i] = i + 1;
    }
  }
  return in;
}

testing::RejectionStats stats_of(const std::vector<int>& truth, const FeatureFilterVerdict& v) {
  std::vector<int> t(truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i)
    t[i] = truth[i] == 1 ? testing::kDynamic : truth[i] == 0 ? testing::kStatic : testing::kUnknown;
  return testing::rejection_stats(t, v.dynamic, &v.tested);
}

double rotation_error_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180 / M_PI;
}

struct Case {
  const char* name;
  bool distorted, depth_image, poses;
  FlowResult::Model model;
};

TEST(FlowFilter, FlagsAnIndependentlyMovingPatchAndNotTheTissue) {
  const Case cases[] = {
      {"depth image, poses", false, true, true, FlowResult::Model::kCameraMotion},
      {"map-point depth, poses", false, false, true, FlowResult::Model::kCameraMotion},
      {"no poses: homography", false, false, false, FlowResult::Model::kHomography},
      {"distorted images, map-point depth", true, false, true, FlowResult::Model::kCameraMotion},
  };
  const PlaneScene plain = make_plane_scene(false);
  const PlaneScene distorted = make_plane_scene(true);
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const PlaneScene& s = c.distorted ? distorted : plain;
    std::vector<int> truth;
    const FeatureFilterInput in = plane_input(s, c.depth_image, c.poses, truth);
    FlowFilter filter(FlowOptions{});
    FeatureFilterVerdict v;
    filter.evaluate(in, v);
    const FlowResult& r = filter.last_result();
    ASSERT_EQ(r.model, c.model);
    const testing::RejectionStats st = stats_of(truth, v);
    ASSERT_GT(st.dynamic, 150);
    ASSERT_GT(st.statics, 600);
    EXPECT_GE(st.recall(), 0.97) << st.dynamic_rejected << "/" << st.dynamic;
    EXPECT_LE(st.false_rate(), 0.01) << st.static_rejected << "/" << st.statics;
    if (c.model == FlowResult::Model::kCameraMotion) {
      // The prediction was 0.3 deg off; the samples bring it back.
      const Eigen::Isometry3d T_pc_true = s.T_cw_previous * s.T_cw_current.inverse();
      EXPECT_LT(rotation_error_deg(r.T_previous_current, T_pc_true), 0.05);
      EXPECT_LT(r.sigma_px, 0.3);
    }
  }
}

TEST(FlowFilter, WithoutAPreviousImageOrTooFewSamplesItGivesNoVerdict) {
  const PlaneScene s = make_plane_scene(false);
  std::vector<int> truth;
  FeatureFilterInput in = plane_input(s, true, true, truth);
  in.previous_grey = cv::Mat();
  FlowFilter filter(FlowOptions{});
  FeatureFilterVerdict v;
  filter.evaluate(in, v);
  EXPECT_EQ(filter.last_result().model, FlowResult::Model::kNone);
  for (std::size_t i = 0; i < v.tested.size(); ++i) ASSERT_EQ(v.tested[i] + v.dynamic[i], 0);
  // A flat image has no texture to measure flow on.
  in = plane_input(s, true, true, truth);
  in.grey = cv::Mat(s.current.size(), CV_8UC1, cv::Scalar(128));
  in.previous_grey = in.grey.clone();
  filter.evaluate(in, v);
  EXPECT_EQ(filter.last_result().model, FlowResult::Model::kNone);
  EXPECT_EQ(filter.last_result().measured, 0);
}

TEST(FlowFilter, SuspectedSamplesStayOutOfTheMotionEstimate) {
  // The instrument covers 56 % of the view: left in, it carries the
  // homography; suspected (a network flagged it), the tissue's motion is found.
  PlaneScene s = make_plane_scene(false);
  s.instrument = cv::Rect(60, 60, 520, 330);  // 56 % of the view
  s.current = render(s, s.T_cw_current, {0, 0}, nullptr);
  s.previous = render(s, s.T_cw_previous, s.instrument_shift, nullptr);
  std::vector<int> truth;
  FeatureFilterInput in = plane_input(s, false, false, truth);
  FlowFilter filter(FlowOptions{});
  FeatureFilterVerdict v;
  filter.evaluate(in, v);
  ASSERT_EQ(filter.last_result().model, FlowResult::Model::kHomography);
  const testing::RejectionStats unsuspected = stats_of(truth, v);
  EXPECT_LT(unsuspected.recall(), 0.5);  // the patch's motion won

  in.suspected_dynamic.assign(in.keypoints.size(), 0);
  for (std::size_t i = 0; i < truth.size(); ++i) in.suspected_dynamic[i] = truth[i] != 0;
  filter.evaluate(in, v);
  const testing::RejectionStats suspected = stats_of(truth, v);
  EXPECT_GE(suspected.recall(), 0.97) << suspected.dynamic_rejected << "/" << suspected.dynamic;
  EXPECT_LE(suspected.false_rate(), 0.02) << suspected.static_rejected << "/" << suspected.statics;
}

TEST(FlowFilter, SyntheticInstrumentsAgainstGroundTruth) {
  // The realistic scene's look (texture, light, noise, blur) with three
  // crossing instruments, a tuning seed; its lens distortion off, because
  // the ground-truth correspondences here assume a pinhole camera.
  synthetic::SyntheticEndoscopeOptions so;
  so.seed = 7;
  so.instruments = 3;
  so.instrument_spread = -1;
  so.camera_effects.distortion = false;
  const synthetic::SyntheticEndoscope gen(so);
  int detectable = 0, detected = 0, statics = 0, false_alarms = 0;
  for (std::uint64_t frame : {60u, 120u, 180u}) {
    testing::SyntheticPairOptions po;
    po.frame = frame;
    po.gap = 1;  // consecutive frames, as the tracker gives them
    po.references = {1};
    // A sample's window is 15 px and a feature takes its four nearest
    // samples (12 px apart): tissue within 12 px of an instrument shares its
    // flow and has no definite truth for this filter.
    po.ambiguous_px = 12;
    const auto pair = testing::make_synthetic_pair(gen, po);
    for (bool depth_image : {true, false}) {
      FeatureFilterInput in = pair->input;
      if (!depth_image) in.frame = nullptr;  // monocular: depth from the map points
      FlowFilter filter(FlowOptions{});
      FeatureFilterVerdict v;
      filter.evaluate(in, v);
      ASSERT_EQ(filter.last_result().model, FlowResult::Model::kCameraMotion);
      for (std::size_t i = 0; i < pair->truth.size(); ++i) {
        if (!v.tested[i]) continue;
        if (pair->truth[i] == testing::kStatic) {
          ++statics;
          false_alarms += v.dynamic[i];
        } else if (pair->truth[i] == testing::kDynamic && pair->motion_px[i] > 3.0) {
          ++detectable;
          detected += v.dynamic[i];
        }
      }
    }
  }
  ASSERT_GT(detectable, 50);
  ASSERT_GT(statics, 1000);
  // Measured 2026-12-25: 88 % of the detectable features (83 of 94), 5.0 % false
  // alarms, which lie along the instruments' edges and in their moving
  // shadows (dark tissue whose look changes with them).
  EXPECT_GE(static_cast<double>(detected) / detectable, 0.7) << detected << "/" << detectable;
  EXPECT_LT(static_cast<double>(false_alarms) / statics, 0.08) << false_alarms << "/" << statics;
}

TEST(FlowFilter, OptionsAreCheckedAndItIsABuiltInFilter) {
  FlowOptions o;
  o.grid_step_px = 2;
  EXPECT_NE(o.validate().find("grid_step_px = 2"), std::string::npos);
  EXPECT_THROW(FlowFilter{o}, std::invalid_argument);
  o = FlowOptions{};
  o.min_moved_share = 0;
  EXPECT_NE(o.validate().find("min_moved_share"), std::string::npos);
  EXPECT_TRUE(FlowOptions{}.validate().empty());
  const auto sel = parse_feature_filter_params({"flow"}, {"flow.threshold_px=2.5", "flow.grid_step_px=16"});
  const auto filter = make_feature_filter("flow", sel[0].params);
  ASSERT_NE(filter, nullptr);
  EXPECT_NE(dynamic_cast<FlowFilter*>(filter.get()), nullptr);
}

}  // namespace
}  // namespace mspipe::slam
