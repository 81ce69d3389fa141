// The realistic effects of the synthetic scene, one at a time against the
// ideal render (so each measured difference is that effect's alone), with
// bounds a broken effect fails.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "camera_effects.hpp"
#include "depth_noise.hpp"
#include "kinematic_noise.hpp"
#include "real_texture.hpp"
#include "synthetic_endoscope.hpp"

namespace mspipe::synthetic {
namespace {

/// Realistic mode with every effect off; the test switches on what it measures.
SyntheticEndoscopeOptions only(int width = 320, int height = 240) {
  SyntheticEndoscopeOptions o;
  o.switch_off_realism();
  o.width = width;
  o.height = height;
  o.tof = false;
  return o;
}

cv::Mat grey_f(const cv::Mat& bgr) {
  cv::Mat g;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  g.convertTo(g, CV_32F);
  return g;
}

TEST(Realism, SensorNoiseHasTheConfiguredShotAndReadNoise) {
  SyntheticEndoscopeOptions o = only();
  const SyntheticSample ideal = SyntheticEndoscope(o).render(5);
  o.camera_effects.noise = true;
  o.camera_effects.read_noise_dn = 2.0;
  o.camera_effects.shot_noise_gain = 0.2;
  const SyntheticSample noisy = SyntheticEndoscope(o).render(5);
  // Per channel: var(noisy - ideal) = read^2 + gain * level, plus 1/12 for rounding to 8 bit.
  double sum_sq = 0, sum_pred = 0;
  std::size_t n = 0;
  for (int y = 0; y < ideal.frame.image.rows; ++y)
    for (int x = 0; x < ideal.frame.image.cols; ++x)
      for (int c = 0; c < 3; ++c) {
        const double a = ideal.frame.image.at<cv::Vec3b>(y, x)[c], b = noisy.frame.image.at<cv::Vec3b>(y, x)[c];
        if (a < 20 || a > 230) continue;  // no clipping
        sum_sq += (b - a) * (b - a);
        sum_pred += 4.0 + 0.2 * a + 1.0 / 12.0;
        ++n;
      }
  ASSERT_GT(n, 50000u);
  EXPECT_NEAR(sum_sq / sum_pred, 1.0, 0.08);
  // Not white on a flat signal only: brighter pixels are noisier (shot noise).
  double lo_sq = 0, hi_sq = 0;
  std::size_t lo_n = 0, hi_n = 0;
  for (int y = 0; y < ideal.frame.image.rows; ++y)
    for (int x = 0; x < ideal.frame.image.cols; ++x) {
      const double a = ideal.frame.image.at<cv::Vec3b>(y, x)[2], b = noisy.frame.image.at<cv::Vec3b>(y, x)[2];
      if (a > 30 && a < 70) lo_sq += (b - a) * (b - a), ++lo_n;
      if (a > 150 && a < 220) hi_sq += (b - a) * (b - a), ++hi_n;
    }
  ASSERT_GT(lo_n, 500u);
  ASSERT_GT(hi_n, 500u);
  EXPECT_GT(hi_sq / hi_n, 1.5 * lo_sq / lo_n);
}

TEST(Realism, VignettingDarkensTheCornersByTheConfiguredFraction) {
  SyntheticEndoscopeOptions o = only();
  const SyntheticSample ideal = SyntheticEndoscope(o).render(2);
  o.camera_effects.vignetting = true;
  o.camera_effects.vignetting_strength = 0.4;
  const SyntheticEndoscope gen(o);
  const SyntheticSample v = gen.render(2);
  const cv::Mat a = grey_f(ideal.frame.image), b = grey_f(v.frame.image);
  auto ratio = [&](cv::Rect r) { return cv::sum(b(r))[0] / cv::sum(a(r))[0]; };
  EXPECT_NEAR(ratio(cv::Rect(150, 110, 20, 20)), 1.0, 0.02);
  // The 8x8 corner patch centre lies at 0.97-0.98 of the corner radius: 1 - 0.4 r^2.
  EXPECT_NEAR(ratio(cv::Rect(0, 0, 8, 8)), 1.0 - 0.4 * 0.955, 0.04);
  EXPECT_NEAR(ratio(cv::Rect(312, 232, 8, 8)), 1.0 - 0.4 * 0.955, 0.04);
}

TEST(Realism, AutoExposureBringsTheBrightnessTowardsItsTarget) {
  SyntheticEndoscopeOptions o = only();
  const double before = cv::mean(grey_f(SyntheticEndoscope(o).render(9).frame.image))[0];
  o.camera_effects.auto_exposure = true;
  o.camera_effects.exposure_hunting = 0.0;
  for (double target : {60.0, 180.0}) {
    o.camera_effects.exposure_target = target;
    const double after = cv::mean(grey_f(SyntheticEndoscope(o).render(9).frame.image))[0];
    EXPECT_LT(std::abs(after - target), 0.6 * std::abs(before - target)) << before << " -> " << after;
  }
  // The gain changes with what is in view: frames differ in gain.
  o.camera_effects.exposure_target = 110;
  o.camera_effects.exposure_hunting = 0.05;
  const CameraEffects effects(o.camera_effects, SyntheticEndoscope(o).camera());
  const cv::Mat dark(240, 320, CV_8UC3, cv::Scalar::all(40)), bright(240, 320, CV_8UC3, cv::Scalar::all(160));
  EXPECT_GT(effects.exposure_gain(dark, 0.0), 1.5);
  EXPECT_LT(effects.exposure_gain(bright, 0.0), 0.9);
}

TEST(Realism, LensDistortionMatchesTheCameraModel) {
  SyntheticEndoscopeOptions o = only(640, 480);
  o.camera_effects.distortion = true;
  o.gt_points = 4000;
  o.instruments = 0;
  const SyntheticEndoscope gen(o);
  const CameraModel& cam = gen.camera();
  ASSERT_EQ(cam.distortion_model, CameraModel::Distortion::kRadialTangential);
  ASSERT_EQ(cam.distortion.size(), 5u);
  const SyntheticSample s = gen.render(11);
  EXPECT_EQ(s.frame.camera.distortion, cam.distortion);
  const Eigen::Isometry3d T_cw = s.groundtruth.T_world_camera.inverse();
  const cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  // Back-projects a rendered pixel through the model (undistortion) at its rendered depth.
  auto back_project = [&](int u, int v) {
    std::vector<cv::Point2d> px{{static_cast<double>(u), static_cast<double>(v)}}, n;
    cv::undistortPoints(px, n, K, cam.distortion, cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 40, 1e-12));
    const double z = s.depth_truth.at<float>(v, u);
    return Eigen::Vector3d(n[0].x * z, n[0].y * z, z);
  };
  auto near_silhouette = [&](int u, int v) {
    double lo = 1e9, hi = 0;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const double d = s.depth_truth.at<float>(v + dy, u + dx);
        lo = std::min(lo, d), hi = std::max(hi, d);
      }
    return hi - lo > 0.003;
  };
  int inside = 0, on_point = 0, border = 0, pinhole_misses = 0;
  double worst_opencv = 0;
  for (const auto& pt : *s.points.points) {
    const Eigen::Vector3d pc = T_cw * Eigen::Vector3d(pt.x, pt.y, pt.z);
    if (pc.z() <= 0) continue;
    const Eigen::Vector2d uv = project_distorted(cam, pc);
    if (uv.x() < 2 || uv.y() < 2 || uv.x() > cam.width - 3 || uv.y() > cam.height - 3) continue;
    // Our projection is OpenCV's.
    std::vector<cv::Point3d> obj{{pc.x(), pc.y(), pc.z()}};
    std::vector<cv::Point2d> img;
    cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, cam.distortion, img);
    worst_opencv = std::max(worst_opencv, std::hypot(img[0].x - uv.x(), img[0].y - uv.y()));
    const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
    if (near_silhouette(u, v)) continue;
    ++inside;
    // The pixel the model gives shows the point: back-projected, within 0.3 mm (about 2 px).
    if ((back_project(u, v) - pc).norm() < 3e-4) ++on_point;
    // Ignoring the model (plain pinhole) misses by millimetres near the border.
    const Eigen::Vector2d pin = cam.project(pc);
    if (std::hypot(pin.x() - cam.cx, pin.y() - cam.cy) < 250) continue;
    const int pu = static_cast<int>(std::lround(pin.x())), pv = static_cast<int>(std::lround(pin.y()));
    if (pu < 2 || pv < 2 || pu > cam.width - 3 || pv > cam.height - 3) continue;
    ++border;
    if ((back_project(pu, pv) - pc).norm() > 1e-3) ++pinhole_misses;
  }
  EXPECT_LT(worst_opencv, 1e-6);
  ASSERT_GT(inside, 300);
  EXPECT_GT(on_point, 0.95 * inside) << inside;
  ASSERT_GT(border, 50);
  EXPECT_GT(pinhole_misses, 0.9 * border);
}

TEST(Realism, MotionBlurFollowsTheCameraMotion) {
  SyntheticEndoscopeOptions o = only();
  o.motion.period_s = 1.5;  // a fast sweep
  const SyntheticSample sharp = SyntheticEndoscope(o).render(20);
  o.camera_effects.motion_blur = true;
  o.camera_effects.exposure_s = 0.03;
  const SyntheticSample blurred = SyntheticEndoscope(o).render(20);
  auto sharpness = [](const cv::Mat& bgr) {
    cv::Mat lap;
    cv::Laplacian(grey_f(bgr), lap, CV_32F);
    return cv::mean(cv::abs(lap))[0];
  };
  EXPECT_LT(sharpness(blurred.frame.image), 0.8 * sharpness(sharp.frame.image));
  // Ground truth is not blurred.
  EXPECT_EQ(cv::countNonZero(blurred.frame.labels != sharp.frame.labels), 0);
  // A still camera: no blur at all.
  o.motion.pivot_amplitude_deg = o.motion.roll_amplitude_deg = o.motion.insertion_amplitude_m = 0;
  const cv::Mat still_blurred = SyntheticEndoscope(o).render(20).frame.image;
  o.camera_effects.motion_blur = false;
  const cv::Mat still = SyntheticEndoscope(o).render(20).frame.image;
  EXPECT_EQ(cv::norm(still, still_blurred, cv::NORM_INF), 0.0);
}

TEST(Realism, DepthNoiseGrowsWithDepthAndTheTruthStaysExact) {
  SyntheticEndoscopeOptions o = only();
  const SyntheticSample ideal = SyntheticEndoscope(o).render(4);
  o.depth_noise.enabled = true;
  o.depth_noise.rgbd.std_at_reference_m = 0.0008;
  o.depth_noise.rgbd.reference_depth_m = 0.07;
  const SyntheticSample s = SyntheticEndoscope(o).render(4);
  EXPECT_EQ(cv::norm(ideal.frame.depth, s.depth_truth, cv::NORM_INF), 0.0) << "depth truth must stay exact";
  // Residual std by depth bin against the model.
  std::vector<double> sum(3, 0), n(3, 0);
  const double edges[4] = {0.04, 0.065, 0.08, 0.12};
  int valid = 0, dropped = 0;
  for (int y = 0; y < s.frame.depth.rows; ++y)
    for (int x = 0; x < s.frame.depth.cols; ++x) {
      const double t = s.depth_truth.at<float>(y, x), m = s.frame.depth.at<float>(y, x);
      if (t <= 0) continue;
      if (m <= 0) {
        ++dropped;
        continue;
      }
      ++valid;
      for (int b = 0; b < 3; ++b)
        if (t >= edges[b] && t < edges[b + 1]) {
          const double sd = depth_noise_std(o.depth_noise.rgbd, t);
          sum[b] += (m - t) * (m - t) / (sd * sd);
          n[b] += 1;
        }
    }
  for (int b = 0; b < 3; ++b) {
    if (n[b] < 500) continue;
    EXPECT_NEAR(std::sqrt(sum[b] / n[b]), 1.0, 0.08) << "bin " << b;
  }
  EXPECT_GT(dropped, 0);
  EXPECT_LT(dropped, valid / 10);
  // The model itself: quadratic in depth for RGB-D, linear for ToF.
  EXPECT_NEAR(depth_noise_std(o.depth_noise.rgbd, 0.14) / depth_noise_std(o.depth_noise.rgbd, 0.07), 4.0, 1e-9);
  DepthNoiseModel tof = o.depth_noise.tof;
  tof.std_at_reference_m = 0.001;  // the renderer takes it from tof_noise_std_m
  EXPECT_NEAR(depth_noise_std(tof, 0.14) / depth_noise_std(tof, 0.07), 2.0, 1e-9);
}

TEST(Realism, DepthDropsOutAtEdgesAndOnHighlights) {
  cv::Mat depth(100, 100, CV_32FC1, cv::Scalar(0.06f));
  depth(cv::Rect(50, 0, 50, 100)).setTo(0.09f);  // a depth step at x = 50
  cv::Mat specular(100, 100, CV_32FC1, cv::Scalar(0.0f));
  specular(cv::Rect(10, 10, 10, 10)).setTo(0.9f);  // a saturated highlight
  DepthNoiseModel m;
  m.edge_dropout = 0.7;
  m.hole_fraction = 0.0;
  std::mt19937_64 rng(5);
  cv::Mat d = depth.clone();
  apply_depth_noise(d, specular, m, rng);
  EXPECT_EQ(cv::countNonZero(d(cv::Rect(10, 10, 10, 10)) > 0), 0) << "highlight pixels have no depth";
  const int edge_dropped = 200 - cv::countNonZero(d(cv::Rect(49, 0, 2, 100)) > 0);
  EXPECT_NEAR(edge_dropped / 200.0, 0.7, 0.1);
  EXPECT_EQ(cv::countNonZero(d(cv::Rect(25, 30, 20, 60)) > 0), 20 * 60) << "away from edges nothing is dropped";
}

TEST(Realism, ToFNoiseGrowsWithDepthAndHasHoles) {
  SyntheticEndoscopeOptions o = only();
  o.tof = true;
  o.tof_noise_std_m = 0.001;
  const SyntheticSample ideal_tof = [&] {
    SyntheticEndoscopeOptions q = o;
    q.tof_noise_std_m = 0.0;
    return SyntheticEndoscope(q).render(6);
  }();
  o.depth_noise.enabled = true;
  const SyntheticSample s = SyntheticEndoscope(o).render(6);
  double sum = 0;
  int n = 0, holes = 0, valid = 0;
  for (int y = 0; y < s.tof.depth.rows; ++y)
    for (int x = 0; x < s.tof.depth.cols; ++x) {
      const double t = ideal_tof.tof.depth.at<float>(y, x), m = s.tof.depth.at<float>(y, x);
      if (t <= 0) continue;
      ++valid;
      if (m <= 0) {
        ++holes;
        continue;
      }
      const double sd = 0.001 * t / 0.07;
      sum += (m - t) * (m - t) / (sd * sd);
      ++n;
    }
  ASSERT_GT(n, 10000);
  EXPECT_NEAR(std::sqrt(sum / n), 1.0, 0.08);
  EXPECT_GT(holes, 0);
  EXPECT_LT(holes, valid / 5);
}

TEST(Realism, KinematicBiasDriftsAndSlamIsToldTheNominalCovariance) {
  SyntheticEndoscopeOptions o = only(64, 48);
  o.rate_hz = 5;
  o.kinematic_translation_std_m = 0.0005;
  o.kinematic_rotation_std_deg = 0.05;
  o.kinematic_bias.enabled = true;
  o.kinematic_bias.translation_std_m = 0.003;
  o.kinematic_bias.time_constant_s = 4.0;
  o.kinematic_bias.nominal_translation_std_m = 0.002;
  o.kinematic_bias.nominal_rotation_std_deg = 0.4;
  const SyntheticEndoscope gen(o);
  const int frames = 2500;  // 500 s: 125 correlation times
  std::vector<Eigen::Vector3d> e(frames);
  for (int k = 0; k < frames; ++k) {
    const CameraPose p = gen.kinematic_pose(static_cast<std::uint64_t>(k));
    e[static_cast<std::size_t>(k)] = p.T_world_camera.translation() - gen.groundtruth_pose(k).translation();
    if (k == 0) {
      // The published covariance is the nominal one, not the generator's (white + bias) truth.
      EXPECT_NEAR(p.covariance(3, 3), 0.002 * 0.002, 1e-15);
      EXPECT_NEAR(p.covariance(0, 0), std::pow(0.4 * M_PI / 180.0, 2), 1e-15);
      EXPECT_EQ(p.covariance(0, 1), 0.0);
    }
  }
  // Total std: sqrt(bias^2 + white^2) per axis, within 20 % (125 correlation times).
  double ss = 0, sd = 0;
  for (int k = 0; k < frames; ++k) ss += e[static_cast<std::size_t>(k)].squaredNorm();
  EXPECT_NEAR(std::sqrt(ss / (3.0 * frames)), std::hypot(0.003, 0.0005), 0.2 * 0.003);
  // Frame to frame the error changes by the white part only: the bias is slow.
  for (int k = 1; k < frames; ++k)
    sd += (e[static_cast<std::size_t>(k)] - e[static_cast<std::size_t>(k - 1)]).squaredNorm();
  const double step = std::sqrt(sd / (3.0 * (frames - 1)));
  EXPECT_LT(step, 0.0005 * std::sqrt(2.0) * 1.3);
  EXPECT_GT(step, 0.0005 * std::sqrt(2.0) * 0.8);
  // Correlated over a fraction of the time constant, not over many.
  auto correlation = [&](int lag) {
    double num = 0, den = 0;
    for (int k = 0; k + lag < frames; ++k) {
      num += e[static_cast<std::size_t>(k)].dot(e[static_cast<std::size_t>(k + lag)]);
      den += e[static_cast<std::size_t>(k)].squaredNorm();
    }
    return num / den;
  };
  EXPECT_GT(correlation(5), 0.65);   // 1 s
  EXPECT_LT(correlation(150), 0.3);  // 30 s
  // Switched off: white noise with its true variance published (the ideal scene).
  o.kinematic_bias.enabled = false;
  const CameraPose white = SyntheticEndoscope(o).kinematic_pose(3);
  EXPECT_NEAR(white.covariance(3, 3), 0.0005 * 0.0005, 1e-15);
}

TEST(Realism, KinematicBiasIsTheSameWhateverTheOrder) {
  KinematicBiasOptions b;
  const KinematicBias bias(b, 7);
  const auto late = bias.at(33.3);
  (void)bias.at(1.0);
  EXPECT_EQ(bias.at(33.3), late);
  EXPECT_NE(KinematicBias(b, 8).at(33.3), late);
}

// 10-40 % of the view at the defaults (2 instruments), measured on the mask,
// the tips moving towards and away from the camera and one entering the view.
TEST(Realism, InstrumentsCoverTenToFortyPercentAndMoveInDepth) {
  SyntheticEndoscopeOptions o = only();
  o.realistic_tools.enabled = true;
  const SyntheticEndoscope gen(o);
  ASSERT_EQ(gen.instruments().count(), 2);
  double sum = 0, lo = 1, hi = 0;
  int frames = 0;
  for (std::uint64_t k = 0; k < 600; k += 15, ++frames) {
    const cv::Mat mask = gen.render(k).frame.mask;
    const double f = static_cast<double>(cv::countNonZero(mask)) / static_cast<double>(mask.total());
    sum += f, lo = std::min(lo, f), hi = std::max(hi, f);
  }
  const double mean = sum / frames;
  std::printf("instrument coverage at the defaults: mean %.3f, min %.3f, max %.3f\n", mean, lo, hi);
  EXPECT_GT(mean, 0.10) << lo << " " << hi;
  EXPECT_LT(mean, 0.40) << lo << " " << hi;
  // Tip depth in the camera varies by centimetres, not only sideways.
  for (int i = 0; i < 2; ++i) {
    double zmin = 1, zmax = 0;
    for (double t = 3.0; t < 20.0; t += 0.25) {
      const double z = (gen.groundtruth_pose_at(t).inverse() * gen.instruments().tip(i, t)).z();
      zmin = std::min(zmin, z), zmax = std::max(zmax, z);
    }
    EXPECT_GT(zmax - zmin, 0.008) << "instrument " << i;
  }
  // Instrument 0 is in view in the first frame; instrument 1 enters from its trocar's side.
  const CameraModel& cam = gen.camera();
  auto in_view = [&](int i, double t) {
    const Eigen::Vector3d pc = gen.groundtruth_pose_at(t).inverse() * gen.instruments().tip(i, t);
    const Eigen::Vector2d uv = cam.project(pc);
    return pc.z() > 0 && uv.x() >= 0 && uv.y() >= 0 && uv.x() < cam.width && uv.y() < cam.height;
  };
  EXPECT_TRUE(in_view(0, 0.0));
  EXPECT_FALSE(in_view(1, 0.0));
  EXPECT_TRUE(in_view(1, 4.0));
}

TEST(Realism, InstrumentsHaveMarkingsAndTheirLabelMatchesTheMask) {
  SyntheticEndoscopeOptions o = only();
  o.realistic_tools.enabled = true;
  o.shading.enabled = true;
  const SyntheticEndoscope gen(o);
  const SyntheticSample s = gen.render(150);
  EXPECT_EQ(cv::countNonZero((s.frame.labels == gen.instrument_label()) != s.frame.mask), 0);
  // Tools: dark shafts with bright marks and highlights: a wide spread of grey levels in the mask.
  const cv::Mat g = grey_f(s.frame.image);
  cv::Mat mean, sd;
  cv::meanStdDev(g, mean, sd, s.frame.mask);
  EXPECT_GT(sd.at<double>(0), 25.0);
  const ToolTexture t;
  EXPECT_GT(t.shaft(ToolStyle::kRobotic, 0.012f, 0.5f).x(), 150.0f);  // white ring
  EXPECT_LT(t.shaft(ToolStyle::kRobotic, 0.090f, 0.5f).x(), 40.0f);   // black shaft
  EXPECT_GT(t.shaft(ToolStyle::kRobotic, 0.003f, 0.5f).x(), 100.0f);  // metal clevis
}

TEST(Realism, HighlightsMoveWithTheLight) {
  SyntheticEndoscopeOptions o = only();
  o.instruments = 0;
  o.shading.enabled = true;
  o.shading.relief = 0;
  o.shading.shadows = false;
  auto highlight_x = [&](double light_x) {
    SyntheticEndoscopeOptions q = o;
    q.shading.light_offset_m = Eigen::Vector3d(light_x, 0.0, 0.0);
    const cv::Mat with = grey_f(SyntheticEndoscope(q).render(0).frame.image);
    q.shading.tissue_specular = 0;
    const cv::Mat without = grey_f(SyntheticEndoscope(q).render(0).frame.image);
    const cv::Mat h = with - without;
    const cv::Moments m = cv::moments(h);
    EXPECT_GT(m.m00, 1000.0);
    return m.m10 / m.m00;
  };
  EXPECT_GT(highlight_x(0.01), highlight_x(-0.01) + 5.0);
}

TEST(Realism, InstrumentsCastShadows) {
  SyntheticEndoscopeOptions o = only();
  o.shading.enabled = true;
  o.shading.light_offset_m = Eigen::Vector3d(0.0, 0.008, 0.0);
  o.instrument_clearance_m = 0.004;
  const cv::Mat lit = grey_f([&] {
    SyntheticEndoscopeOptions q = o;
    q.shading.shadows = false;
    return SyntheticEndoscope(q).render(40).frame.image;
  }());
  const SyntheticSample s = SyntheticEndoscope(o).render(40);
  const cv::Mat shadowed = grey_f(s.frame.image);
  const cv::Mat tissue = s.frame.mask == 0;
  const cv::Mat darker = (shadowed < 0.7 * lit) & tissue;
  EXPECT_GT(cv::countNonZero(darker), 150);
  EXPECT_EQ(cv::countNonZero((shadowed > lit + 0.5) & tissue), 0) << "shadows only darken";
}

TEST(Realism, EverythingOnIsDeterministicAndDiffersFromIdeal) {
  SyntheticEndoscopeOptions o;
  o.width = 320;
  o.height = 240;
  o.stereo = true;
  o.real_texture.source = "/nonexistent/textures.txt";  // the procedural fallback, recorded
  const SyntheticEndoscope a(o), b(o);
  EXPECT_FALSE(a.real_texture());
  EXPECT_EQ(a.texture_source().rfind("procedural (", 0), 0u) << a.texture_source();
  (void)b.render(2);
  const SyntheticSample sa = a.render(8), sb = b.render(8);
  EXPECT_EQ(cv::norm(sa.frame.image, sb.frame.image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(sa.frame.right, sb.frame.right, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(sa.frame.depth, sb.frame.depth, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(sa.tof.depth, sb.tof.depth, cv::NORM_INF), 0.0);
  SyntheticEndoscopeOptions i = o;
  i.realism = Realism::kIdeal;
  EXPECT_GT(cv::norm(SyntheticEndoscope(i).render(8).frame.image, sa.frame.image, cv::NORM_L1), 1e5);
}

TEST(RealTexture, OnlyTrainSplitFramesAreUsed) {
  const std::string matches = R"({"10_100": {"file_name": "10_100.jpg", "folders": ["semseg", "train"]},)"
                              R"( "11_5": {"file_name": "11_5.jpg", "folders": ["semseg", "val"]},)"
                              R"( "165_1": {"file_name": "165_1.jpg", "folders": ["semseg", "train"]}})";
  EXPECT_TRUE(usable_for_texture("10_100", matches));
  EXPECT_FALSE(usable_for_texture("11_5", matches));   // val
  EXPECT_FALSE(usable_for_texture("165_1", matches));  // a test video, whatever the file says
  EXPECT_FALSE(usable_for_texture("12_7", matches));   // not in the split: refused
  EXPECT_TRUE(usable_for_texture("12_7", ""));         // no split file: only test videos are refused
  EXPECT_FALSE(usable_for_texture("188_30", ""));
}

TEST(RealTexture, RealFramesFromTheSharedDataTrainSplit) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(MSPIPE_SHARED_DATA) / "surgical_images";
  if (!fs::is_regular_file(root / "texture_candidates.txt")) GTEST_SKIP() << "no " << root;
  RealTextureOptions r;
  r.source = (root / "texture_candidates.txt").string();
  r.max_images = 100;
  const TextureImages found = find_texture_images(r, 1);
  ASSERT_GT(found.images.size(), 10u);
  EXPECT_GT(found.refused_split, 0);
  // Check each against matches.json independently: train only.
  std::ifstream in(root / "endoscapes_seg50" / "matches.json");
  std::stringstream text;
  text << in.rdbuf();
  const std::string matches = text.str();
  for (const std::string& image : found.images) {
    const std::string stem = fs::path(image).stem().string();
    const auto at = matches.find("\"" + stem + "\"");
    ASSERT_NE(at, std::string::npos) << stem;
    const std::string entry = matches.substr(at, matches.find(']', at) - at);
    EXPECT_NE(entry.find("\"train\""), std::string::npos) << stem << " is not a train frame";
  }
  // The scene with them: deterministic, and not the procedural texture.
  SyntheticEndoscopeOptions o = only();
  o.real_texture.enabled = true;
  o.real_texture.source = r.source;
  const SyntheticEndoscope a(o), b(o);
  ASSERT_TRUE(a.real_texture()) << a.texture_source();
  EXPECT_EQ(cv::norm(a.render(3).frame.image, b.render(3).frame.image, cv::NORM_INF), 0.0);
  o.real_texture.enabled = false;
  EXPECT_GT(cv::norm(SyntheticEndoscope(o).render(3).frame.image, a.render(3).frame.image, cv::NORM_L1), 1e5);
}

}  // namespace
}  // namespace mspipe::synthetic
