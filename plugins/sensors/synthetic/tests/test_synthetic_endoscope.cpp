#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "mspipe/payloads/surgical_labels.hpp"
#include "synthetic_endoscope.hpp"

namespace mspipe::synthetic {
namespace {

SyntheticEndoscopeOptions breathing_options() {
  SyntheticEndoscopeOptions o = SyntheticEndoscopeOptions::ideal();
  o.breathing.enabled = true;
  o.breathing.rate_hz = 0.3;
  o.breathing.amplitude_m = 0.006;
  o.breathing.direction = Eigen::Vector3d(0.3, 0.2, 1.0);
  return o;
}

bool identical(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  if (a.empty()) return true;
  const std::size_t row = a.cols * a.elemSize();
  for (int r = 0; r < a.rows; ++r)
    if (std::memcmp(a.ptr(r), b.ptr(r), row) != 0) return false;
  return true;
}

// Every ground-truth vertex that projects into the image is either seen at its
// own depth (the rendered surface passes through it) or hidden behind something
// nearer; the renderer never shows a surface behind a ground-truth point.
TEST(SyntheticEndoscope, GroundTruthPointsProjectOntoTheirRenderedDepth) {
  SyntheticEndoscopeOptions o = breathing_options();
  o.gt_points = 4000;
  const SyntheticEndoscope gen(o);
  const CameraModel& cam = gen.camera();
  for (std::uint64_t k : {0u, 41u, 97u, 160u}) {
    const SyntheticSample s = gen.render(k);
    ASSERT_EQ(s.points.points->size(), gen.gt_point_ids().size());
    const Eigen::Isometry3d T_cw = s.groundtruth.T_world_camera.inverse();
    int inside = 0, visible = 0, hidden = 0, edge = 0;
    double worst_visible = 0;
    for (const auto& pt : *s.points.points) {
      const Eigen::Vector3d pc = T_cw * Eigen::Vector3d(pt.x, pt.y, pt.z);
      if (pc.z() <= 0) continue;
      const Eigen::Vector2d uv = cam.project(pc);
      if (uv.x() < 1 || uv.y() < 1 || uv.x() > cam.width - 2 || uv.y() > cam.height - 2) continue;
      ++inside;
      const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
      ASSERT_LE(std::abs(u - uv.x()), 0.5);
      ASSERT_LE(std::abs(v - uv.y()), 0.5);
      const float d = s.frame.depth.at<float>(v, u);
      ASSERT_GT(d, 0.f) << "no surface at the pixel of a ground-truth point";
      // Near a silhouette the pixel centre, up to half a pixel away, may see past the vertex: skip depth edges.
      double lo = 1e9, hi = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          lo = std::min<double>(lo, s.frame.depth.at<float>(v + dy, u + dx));
          hi = std::max<double>(hi, s.frame.depth.at<float>(v + dy, u + dx));
        }
      if (hi - lo > 0.002) {
        ++edge;
        continue;
      }
      // The surface within half a pixel of the vertex: its depth may change by the slope times that distance.
      const double half_px_m = 0.71 * pc.z() / cam.fx;
      const double tol = 1e-4 + 3.0 * half_px_m;
      if (std::abs(d - pc.z()) <= tol) {
        ++visible;
        worst_visible = std::max(worst_visible, std::abs(d - pc.z()));
        // The back-projected pixel lies within half a pixel (plus the depth tolerance) of the point.
        EXPECT_LT((cam.unproject(u, v, d) - pc).norm(), half_px_m + tol);
      } else {
        EXPECT_LT(d, pc.z()) << "frame " << k << ": the image shows a surface behind a ground-truth point";
        ++hidden;
      }
    }
    EXPECT_LT(edge, 0.12 * inside) << "frame " << k;
    EXPECT_GT(inside, 500) << "frame " << k;
    EXPECT_GT(visible, 0.8 * inside) << "frame " << k << ", hidden " << hidden;
    std::printf("frame %d: %d points in view, %d seen at their depth (worst %.2g m), %d hidden, %d at depth edges\n",
                static_cast<int>(k), inside, visible, worst_visible, hidden, edge);
  }
}

// Back-projected depth pixels lie on the deformed tissue mesh (breathing along z keeps it a height field, so the
// mesh's height under a point is exact) or, for instrument pixels, near an instrument shaft axis.
TEST(SyntheticEndoscope, DepthImageLiesOnTheDeformedSurface) {
  SyntheticEndoscopeOptions o = breathing_options();
  o.breathing.direction = Eigen::Vector3d(0, 0, 1);
  o.breathing.amplitude_m = 0.008;
  const SyntheticEndoscope gen(o);
  const Scene& scene = gen.scene();
  const int nx = scene.grid_columns(), ny = scene.grid_rows();
  const double sx = 2 * scene.options().half_width_m / (nx - 1), sy = 2 * scene.options().half_depth_m / (ny - 1);
  const int instrument = gen.instrument_label();
  for (std::uint64_t k : {5u, 80u}) {
    const SyntheticSample s = gen.render(k);
    const double t = gen.timestamp(k);
    std::vector<Eigen::Vector3f> v;
    scene.deform(t, 0.0, v);
    ASSERT_GT(std::abs(scene.breathing_offset(t, 0.0).z()), 0.001) << "pick frames away from zero crossings";
    const Eigen::Isometry3d& T_wc = s.groundtruth.T_world_camera;
    int tissue = 0, tool = 0;
    double worst = 0;
    for (int y = 0; y < s.frame.depth.rows; y += 3) {
      for (int x = 0; x < s.frame.depth.cols; x += 3) {
        const float d = s.frame.depth.at<float>(y, x);
        if (d <= 0) continue;
        const Eigen::Vector3d pw = T_wc * gen.camera().unproject(x, y, d);
        if (s.frame.labels.at<std::uint8_t>(y, x) == instrument) {
          // On a shaft's surface (the polygonal cylinder sags < 0.1 mm), or on the jaws near the tip.
          bool on_tool = false;
          for (int i = 0; i < gen.instruments().count() && !on_tool; ++i) {
            const Eigen::Vector3d a = gen.instruments().path(i).trocar, tip = gen.instruments().tip(i, t);
            const double len = (tip - a).norm();
            const Eigen::Vector3d dir = (tip - a) / len;
            const double along = (pw - a).dot(dir);
            const double radial = (pw - a - along * dir).norm();
            if (along < len - 0.0115) {
              on_tool = std::abs(radial - Instruments::kShaftRadius) < 2e-4;
            } else {
              on_tool = (pw - tip).norm() < 0.016;
            }
          }
          EXPECT_TRUE(on_tool) << "instrument pixel " << x << "," << y << " off every instrument";
          ++tool;
          continue;
        }
        const double fi = (pw.x() - scene.x_min()) / sx, fj = (pw.y() - scene.y_min()) / sy;
        const int i = std::clamp(static_cast<int>(fi), 0, nx - 2), j = std::clamp(static_cast<int>(fj), 0, ny - 2);
        const double fx = fi - i, fy = fj - j;
        const float za = v[j * nx + i].z(), zb = v[j * nx + i + 1].z(), zc = v[(j + 1) * nx + i].z(),
                    zd = v[(j + 1) * nx + i + 1].z();
        const double z = fx >= fy ? za + fx * (zb - za) + fy * (zd - zb) : za + fy * (zc - za) + fx * (zd - zc);
        worst = std::max(worst, std::abs(pw.z() - z));
        ++tissue;
      }
    }
    EXPECT_GT(tissue, 10000);
    EXPECT_GT(tool, 100) << "frame " << k;
    EXPECT_LT(worst, 5e-5) << "frame " << k;
  }
}

TEST(SyntheticEndoscope, PointsAreTheDeformedVerticesWithFixedIds) {
  SyntheticEndoscopeOptions o = breathing_options();
  o.breathing.phase_noise_std_rad = 0.2;
  o.gt_points = 500;
  o.width = 160;
  o.height = 120;
  const SyntheticEndoscope gen(o);
  const std::vector<int>& ids = gen.gt_point_ids();
  ASSERT_EQ(ids.size(), 500u);
  const auto& rest = gen.preoperative_mesh().vertices;
  for (std::uint64_t k : {3u, 20u}) {
    const SyntheticSample s = gen.render(k);
    const Eigen::Vector3d off = gen.scene().breathing_offset(gen.timestamp(k), gen.phase_noise(k));
    ASSERT_EQ(s.points.labels.size(), ids.size());
    for (std::size_t n = 0; n < ids.size(); ++n) {
      const auto i = static_cast<std::size_t>(ids[n]);
      const auto& p = s.points.points->at(n);
      const Eigen::Vector3d expected = rest[i].cast<double>() + gen.scene().weights()[i] * off;
      EXPECT_LT((Eigen::Vector3d(p.x, p.y, p.z) - expected).norm(), 1e-6);
      EXPECT_EQ(s.points.labels[n], gen.preoperative_mesh().labels[i]);
    }
  }
}

TEST(SyntheticEndoscope, InstrumentLabelExactlyWhereTheMaskIs) {
  SyntheticEndoscopeOptions o = SyntheticEndoscopeOptions::ideal();
  o.instruments = 3;
  const SyntheticEndoscope gen(o);
  const int instrument = gen.instrument_label();
  int total = 0;
  for (std::uint64_t k : {0u, 60u, 130u}) {
    const SyntheticSample s = gen.render(k);
    ASSERT_EQ(s.frame.mask.type(), CV_8UC1);
    ASSERT_EQ(s.frame.labels.type(), CV_8UC1);
    const cv::Mat is_tool = s.frame.labels == instrument;
    EXPECT_EQ(cv::countNonZero(is_tool != s.frame.mask), 0) << "frame " << k;
    EXPECT_EQ(cv::countNonZero((s.frame.mask != 0) & (s.frame.mask != 255)), 0);
    total += cv::countNonZero(s.frame.mask);
    // The tissue labels are organ labels, never the instrument one.
    EXPECT_GT(cv::countNonZero(s.frame.labels == surgical_label_id("bladder")), 0);
  }
  EXPECT_GT(total, 3000) << "the instruments should be in view";
}

// instrument_spread below 0 puts each tip past the view's midline, so its
// shaft crosses the view: the 10-40 % coverage of the medical-SLAM scene
// (b), where the default spread gives less. Measured on the mask.
TEST(SyntheticEndoscope, InstrumentSpreadAndClearanceSetTheCoverage) {
  auto coverage = [](double spread, double clearance) {
    SyntheticEndoscopeOptions o = SyntheticEndoscopeOptions::ideal();
    o.width = 320;
    o.height = 240;
    o.instruments = 3;
    o.tof = false;
    o.instrument_spread = spread;
    o.instrument_clearance_m = clearance;
    const SyntheticEndoscope gen(o);
    double sum = 0;
    int frames = 0;
    for (std::uint64_t k = 0; k < 300; k += 15, ++frames) {
      const cv::Mat mask = gen.render(k).frame.mask;
      sum += static_cast<double>(cv::countNonZero(mask)) / static_cast<double>(mask.total());
    }
    return sum / frames;
  };
  const double normal = coverage(1.0, 0.008), crossing = coverage(-1.0, 0.008);
  EXPECT_GT(crossing, 1.5 * normal) << normal << " " << crossing;
  EXPECT_GT(crossing, 0.10);
  EXPECT_LT(crossing, 0.40);
  // Each instrument's tip keeps its mean height above the tissue.
  SyntheticEndoscopeOptions o = SyntheticEndoscopeOptions::ideal();
  o.instrument_clearance_m = 0.02;
  const SyntheticEndoscope high(o);
  for (int i = 0; i < high.instruments().count(); ++i) {
    EXPECT_GE(high.instruments().path(i).clearance_m, 0.02);
    EXPECT_LE(high.instruments().path(i).clearance_m, 0.026);
  }
}

TEST(SyntheticEndoscope, SameSeedSameBytesOtherSeedDiffers) {
  SyntheticEndoscopeOptions o = breathing_options();
  o.width = 320;
  o.height = 240;
  o.stereo = true;
  o.breathing.phase_noise_std_rad = 0.3;
  const SyntheticEndoscope a(o), b(o);
  (void)b.render(3);  // rendering order does not matter
  const SyntheticSample sa = a.render(7), sb = b.render(7);
  EXPECT_TRUE(identical(sa.frame.image, sb.frame.image));
  EXPECT_TRUE(identical(sa.frame.right, sb.frame.right));
  EXPECT_TRUE(identical(sa.frame.depth, sb.frame.depth));
  EXPECT_TRUE(identical(sa.frame.labels, sb.frame.labels));
  EXPECT_TRUE(identical(sa.frame.mask, sb.frame.mask));
  EXPECT_TRUE(identical(sa.tof.depth, sb.tof.depth));
  EXPECT_TRUE(sa.kinematics.T_world_camera.isApprox(sb.kinematics.T_world_camera, 0.0));
  o.seed = 2;
  const SyntheticEndoscope c(o);
  const SyntheticSample sc = c.render(7);
  cv::Mat diff;
  cv::absdiff(sa.frame.image, sc.frame.image, diff);
  cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(diff > 10), sa.frame.image.total() / 10);
  EXPECT_FALSE(identical(sa.tof.depth, sc.tof.depth));
}

TEST(SyntheticEndoscope, KinematicNoiseHasTheConfiguredSpread) {
  SyntheticEndoscopeOptions o = SyntheticEndoscopeOptions::ideal();
  o.kinematic_translation_std_m = 0.002;
  o.kinematic_rotation_std_deg = 0.5;
  o.width = 64;
  o.height = 48;
  const SyntheticEndoscope gen(o);
  const int n = 1000;
  Eigen::Vector3d sum_t = Eigen::Vector3d::Zero(), sum_t2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_r = Eigen::Vector3d::Zero(), sum_r2 = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    const Eigen::Isometry3d gt = gen.groundtruth_pose(static_cast<std::uint64_t>(k));
    const CameraPose kin = gen.kinematic_pose(static_cast<std::uint64_t>(k));
    const Eigen::Vector3d dt = kin.T_world_camera.translation() - gt.translation();
    const Eigen::AngleAxisd aa(gt.linear().transpose() * kin.T_world_camera.linear());
    const Eigen::Vector3d dr = aa.angle() * aa.axis() * 180.0 / M_PI;
    sum_t += dt;
    sum_t2 += dt.cwiseProduct(dt);
    sum_r += dr;
    sum_r2 += dr.cwiseProduct(dr);
  }
  for (int i = 0; i < 3; ++i) {
    const double mt = sum_t[i] / n, st = std::sqrt(sum_t2[i] / n - mt * mt);
    const double mr = sum_r[i] / n, sr = std::sqrt(sum_r2[i] / n - mr * mr);
    EXPECT_NEAR(st, 0.002, 0.002 * 0.1) << "axis " << i;
    EXPECT_NEAR(mt, 0.0, 4 * 0.002 / std::sqrt(n));
    EXPECT_NEAR(sr, 0.5, 0.5 * 0.1) << "axis " << i;
    EXPECT_NEAR(mr, 0.0, 4 * 0.5 / std::sqrt(n));
  }
  // And no noise means the ground truth.
  o.kinematic_translation_std_m = 0;
  o.kinematic_rotation_std_deg = 0;
  const SyntheticEndoscope exact(o);
  EXPECT_TRUE(exact.kinematic_pose(5).T_world_camera.isApprox(exact.groundtruth_pose(5), 1e-15));
}

TEST(SyntheticEndoscope, OpticalAxisPassesThroughTheRcm) {
  SyntheticEndoscopeOptions o = SyntheticEndoscopeOptions::ideal();
  o.width = 64;
  o.height = 48;
  const SyntheticEndoscope gen(o);
  const Eigen::Vector3d rcm = gen.motion().rcm();
  Eigen::Vector3d first = gen.groundtruth_pose(0).translation();
  double max_move = 0, max_turn = 0;
  for (std::uint64_t k = 0; k < 900; k += 7) {
    const Eigen::Isometry3d T = gen.groundtruth_pose(k);
    const Eigen::Matrix3d R = T.linear();
    EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    const Eigen::Vector3d axis = R.col(2), to_rcm = rcm - T.translation();
    EXPECT_LT(to_rcm.cross(axis).norm(), 1e-12) << "frame " << k;
    EXPECT_LT(to_rcm.dot(axis), -0.05) << "the RCM lies behind the camera, on the shaft";
    max_move = std::max(max_move, (T.translation() - first).norm());
    max_turn = std::max(max_turn, std::acos(std::clamp(axis.dot(gen.groundtruth_pose(0).linear().col(2)), -1.0, 1.0)));
  }
  EXPECT_GT(max_move, 0.01);
  EXPECT_GT(max_turn * 180 / M_PI, 5.0);
}

TEST(SyntheticEndoscope, TofDepthAgreesWithTheColourDepthThroughTheExtrinsic) {
  SyntheticEndoscopeOptions o = SyntheticEndoscopeOptions::ideal();
  o.tof_noise_std_m = 0.0;
  o.instruments = 0;
  const SyntheticEndoscope gen(o);
  const SyntheticSample s = gen.render(12);
  const cv::Mat& tof = s.tof.depth;
  ASSERT_EQ(tof.cols, 224);
  ASSERT_EQ(tof.rows, 171);
  ASSERT_EQ(s.tof.camera.width, 224);
  EXPECT_TRUE(s.tof.T_left_right.isApprox(gen.T_colour_tof()));
  int checked = 0, agree = 0;
  for (int y = 0; y < tof.rows; ++y) {
    for (int x = 0; x < tof.cols; ++x) {
      const float d = tof.at<float>(y, x);
      if (d == 0) continue;
      EXPECT_GE(d, o.tof_min_range_m);
      EXPECT_LE(d, o.tof_max_range_m);
      const Eigen::Vector3d pc = s.tof.T_left_right * s.tof.camera.unproject(x, y, d);
      const Eigen::Vector2d uv = s.frame.camera.project(pc);
      const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
      if (u < 0 || v < 0 || u >= s.frame.camera.width || v >= s.frame.camera.height) continue;
      ++checked;
      if (std::abs(s.frame.depth.at<float>(v, u) - pc.z()) < 0.001) ++agree;
    }
  }
  EXPECT_GT(checked, 20000);
  EXPECT_GT(agree, 0.95 * checked);

  // With noise: the difference to the noiseless depth has the configured spread.
  o.tof_noise_std_m = 0.002;
  const SyntheticEndoscope noisy(o);
  const cv::Mat tn = noisy.render(12).tof.depth;
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int y = 0; y < tof.rows; ++y)
    for (int x = 0; x < tof.cols; ++x)
      if (tof.at<float>(y, x) > 0 && tn.at<float>(y, x) > 0) {
        const double e = tn.at<float>(y, x) - tof.at<float>(y, x);
        sum += e, sum2 += e * e, ++n;
      }
  ASSERT_GT(n, 10000);
  EXPECT_NEAR(std::sqrt(sum2 / n - (sum / n) * (sum / n)), 0.002, 0.0002);
}

TEST(SyntheticEndoscope, OutputsHaveTheDocumentedFormat) {
  SyntheticEndoscopeOptions o = SyntheticEndoscopeOptions::ideal();
  o.stereo = true;
  const SyntheticEndoscope gen(o);
  const SyntheticSample s = gen.render(30);
  EXPECT_EQ(s.frame.image.type(), CV_8UC3);
  EXPECT_EQ(s.frame.image.cols, 640);
  EXPECT_EQ(s.frame.image.rows, 480);
  EXPECT_EQ(s.frame.right.type(), CV_8UC3);
  EXPECT_EQ(s.frame.depth.type(), CV_32FC1);
  EXPECT_EQ(s.frame.kind(), Frame::Kind::kStereo);
  EXPECT_DOUBLE_EQ(s.frame.timestamp, 1.0);
  EXPECT_EQ(s.frame.index, 30u);
  EXPECT_NEAR(s.frame.T_left_right.translation().x(), 0.0215, 1e-12);
  EXPECT_EQ(cv::countNonZero(s.frame.depth == 0), 0) << "the cavity fills the view";
  EXPECT_FALSE(identical(s.frame.image, s.frame.right));
  const TriangleMesh& mesh = gen.preoperative_mesh();
  EXPECT_TRUE(mesh.consistent());
  EXPECT_EQ(mesh.label_names.size(), surgical_labels().size());
  EXPECT_EQ(mesh.colours_rgb.size(), mesh.vertices.size());
  EXPECT_EQ(mesh.unit, "m");
}

}  // namespace
}  // namespace mspipe::synthetic
