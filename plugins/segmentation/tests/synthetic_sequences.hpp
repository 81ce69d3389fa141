// Test and benchmark data with known answers, built on the synthetic
// endoscopic scene: a textured patch moving over rendered frames at known
// positions and depth (it leaves the view and comes back), and a peg board
// point cloud with known ring and peg poses. Header-only, shared by the tests
// and bench/segmentation_bench.cpp.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "mspipe/payloads/frame.hpp"
#include "synthetic_endoscope.hpp"

namespace mspipe::segmentation::testing {

/// A seeded high-contrast texture (smoothed noise, thresholded to dark and
/// light blobs, lightly shaded), like a marked catheter segment.
inline cv::Mat textured_patch(int size, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  cv::Mat noise(size / 4 + 2, size / 4 + 2, CV_32FC1);
  for (int y = 0; y < noise.rows; ++y)
    for (int x = 0; x < noise.cols; ++x) noise.at<float>(y, x) = u(rng);
  cv::Mat big;
  cv::resize(noise, big, cv::Size(size, size), 0, 0, cv::INTER_CUBIC);
  cv::Mat patch(size, size, CV_8UC3);
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const float v = big.at<float>(y, x) > 0.5f ? 225.0f : 35.0f;
      const float shade = 0.85f + 0.15f * static_cast<float>(x) / size;
      patch.at<cv::Vec3b>(y, x) =
          cv::Vec3b(cv::saturate_cast<std::uint8_t>(v * shade), cv::saturate_cast<std::uint8_t>(v * shade * 0.95f),
                    cv::saturate_cast<std::uint8_t>(v * shade * 0.9f));
    }
  }
  return patch;
}

struct PatchSequence {
  std::vector<Frame> frames;
  std::vector<cv::Point2d> centres;        ///< true patch centre per frame (pixels)
  std::vector<bool> whole_in_view;         ///< the patch lies entirely inside the image
  std::vector<bool> partly_in_view;        ///< some of it is inside
  std::vector<Eigen::Vector3d> positions;  ///< true 3-D centre (camera frame, m)
  cv::Mat patch;
  double depth_m = 0.05;
};

/// Frames of the synthetic scene (moving endoscope, `instruments` tools) with
/// the patch pasted at integer-free positions: x swings past both image edges,
/// so the patch leaves the view and comes back. The patch is a fronto-parallel
/// plane at depth_m; the frames' depth holds it. `count` < frames renders
/// only the first `count` frames of the path.
inline PatchSequence moving_patch_sequence(int frames, int width = 320, int height = 240, int patch_size = 40,
                                           std::uint64_t seed = 3, int instruments = 2, int count = -1) {
  synthetic::SyntheticEndoscopeOptions o = synthetic::SyntheticEndoscopeOptions::ideal();
  o.width = width;
  o.height = height;
  o.seed = seed;
  o.instruments = instruments;
  o.tof = false;
  o.gt_points = 0;
  const synthetic::SyntheticEndoscope scene(o);
  PatchSequence s;
  s.patch = textured_patch(patch_size, seed + 100);
  const double amplitude = 0.5 * width + 1.5 * patch_size;
  for (int k = 0; k < (count >= 0 ? count : frames); ++k) {
    synthetic::SyntheticSample sample = scene.render(static_cast<std::uint64_t>(k));
    Frame f = sample.frame;
    const double phase = 2.0 * M_PI * k / frames;
    const cv::Point2d c(0.5 * (width - 1) + amplitude * std::sin(phase),
                        0.5 * (height - 1) + 0.2 * height * std::sin(2.0 * phase + 0.3));
    // Paste by warping (sub-pixel position, bilinear), with a mask of the patch's footprint.
    cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, c.x - 0.5 * (patch_size - 1), 0, 1, c.y - 0.5 * (patch_size - 1));
    cv::Mat warped, footprint;
    cv::warpAffine(s.patch, warped, M, f.image.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    cv::warpAffine(cv::Mat(patch_size, patch_size, CV_8UC1, cv::Scalar(255)), footprint, M, f.image.size(),
                   cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    f.image = f.image.clone();
    f.depth = f.depth.clone();
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const int a = footprint.at<std::uint8_t>(y, x);
        if (a == 0) continue;
        cv::Vec3b& p = f.image.at<cv::Vec3b>(y, x);
        const cv::Vec3b q = warped.at<cv::Vec3b>(y, x);
        for (int ch = 0; ch < 3; ++ch) p[ch] = static_cast<std::uint8_t>((q[ch] * 255 + p[ch] * (255 - a) + 127) / 255);
        if (a > 127) f.depth.at<float>(y, x) = static_cast<float>(s.depth_m);
      }
    }
    const double half = 0.5 * patch_size;
    s.whole_in_view.push_back(c.x - half >= 0 && c.y - half >= 0 && c.x + half <= width && c.y + half <= height);
    s.partly_in_view.push_back(c.x + half > 0 && c.x - half < width && c.y + half > 0 && c.y - half < height);
    s.centres.push_back(c);
    s.positions.push_back(f.camera.unproject(c.x, c.y, s.depth_m));
    s.frames.push_back(std::move(f));
  }
  return s;
}

/// One ring or peg of the synthetic peg board.
struct BoardObject {
  bool ring = true;
  std::string colour;
  Eigen::Vector3d centre;  ///< ring: torus centre; peg: middle of its axis
  Eigen::Vector3d axis;    ///< unit
};

struct PegBoard {
  pcl::PointCloud<pcl::PointXYZRGB> cloud;
  std::vector<BoardObject> objects;
};

/// A peg board seen by an RGB-D camera 0.25 m above it, looking down at a
/// slant: a grey board, four coloured pegs (cylinders, radius 2.5 mm, 25 mm
/// tall) and four rings of the same colours (tori, 8 mm centre radius, 1.5 mm
/// tube) at seeded tilted poses beside the pegs. Only surfaces facing the
/// camera are sampled (about 0.5 mm apart), then moved along the viewing ray by
/// Gaussian depth noise of `noise_m`. World frame: board in z = 0, metres.
inline PegBoard peg_board(std::uint64_t seed, double noise_m) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, noise_m > 0 ? noise_m : 1.0);
  const Eigen::Vector3d camera(0.02, -0.09, 0.25);
  PegBoard b;
  auto add = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& n, const cv::Vec3b& rgb) {
    const Eigen::Vector3d ray = p - camera;
    if (n.dot(ray) >= 0) return;  // faces away from the camera
    Eigen::Vector3d q = p;
    if (noise_m > 0) q += noise(rng) * ray.normalized();
    pcl::PointXYZRGB pt;
    pt.x = static_cast<float>(q.x());
    pt.y = static_cast<float>(q.y());
    pt.z = static_cast<float>(q.z());
    pt.r = rgb[0];
    pt.g = rgb[1];
    pt.b = rgb[2];
    b.cloud.push_back(pt);
  };
  const double step = 0.0005;
  for (double x = -0.06; x <= 0.06; x += 2 * step)
    for (double y = -0.05; y <= 0.05; y += 2 * step) add({x, y, 0}, {0, 0, 1}, cv::Vec3b(150, 150, 145));
  const struct {
    const char* name;
    cv::Vec3b rgb;
  } colours[] = {{"red", {210, 30, 30}}, {"yellow", {220, 200, 30}}, {"green", {30, 180, 50}}, {"blue", {30, 60, 210}}};
  for (int i = 0; i < 4; ++i) {
    const double px = -0.04 + 0.027 * i, py = 0.025;
    // Peg: vertical cylinder with a top cap, tilted by a few degrees.
    const double radius = 0.0025, height = 0.025;
    Eigen::Vector3d axis = Eigen::Vector3d(0.05 * u(rng), 0.05 * u(rng), 1.0).normalized();
    const Eigen::Vector3d base(px, py, 0);
    Eigen::Vector3d e1 = axis.cross(Eigen::Vector3d::UnitX()).normalized(), e2 = axis.cross(e1);
    for (double h = 0; h <= height; h += step) {
      for (double a = 0; a < 2 * M_PI; a += step / radius) {
        const Eigen::Vector3d n = std::cos(a) * e1 + std::sin(a) * e2;
        add(base + h * axis + radius * n, n, colours[i].rgb);
      }
    }
    for (double r = 0; r < radius; r += step)
      for (double a = 0; a < 2 * M_PI; a += step / std::max(r, step))
        add(base + height * axis + r * (std::cos(a) * e1 + std::sin(a) * e2), axis, colours[i].rgb);
    b.objects.push_back({false, colours[i].name, base + 0.5 * height * axis, axis});
    // Ring: a torus lying tilted in front of the peg, held above the board.
    const double R = 0.008, r = 0.0015;
    Eigen::Vector3d n = Eigen::Vector3d(0.4 * u(rng), 0.4 * u(rng), 1.0).normalized();
    const Eigen::Vector3d centre(px + 0.004 * u(rng), -0.015 + 0.005 * u(rng), 0.012 + 0.004 * u(rng));
    Eigen::Vector3d f1 = n.cross(Eigen::Vector3d::UnitX()).normalized(), f2 = n.cross(f1);
    for (double a = 0; a < 2 * M_PI; a += step / R) {
      const Eigen::Vector3d radial = std::cos(a) * f1 + std::sin(a) * f2;
      for (double c = 0; c < 2 * M_PI; c += step / r) {
        const Eigen::Vector3d tube = std::cos(c) * radial + std::sin(c) * n;
        add(centre + R * radial + r * tube, tube, colours[i].rgb);
      }
    }
    b.objects.push_back({true, colours[i].name, centre, n});
  }
  return b;
}

}  // namespace mspipe::segmentation::testing
