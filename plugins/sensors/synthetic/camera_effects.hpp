// The endoscope camera's image formation after the ideal render: auto-exposure
// gain, vignetting, motion blur over the shutter time, lens distortion (the
// same radial-tangential model the frame's CameraModel carries) and sensor
// noise (photon shot noise plus read noise). Plain functions of images: the
// renderer decides what to feed them.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "mspipe/payloads/camera_model.hpp"

namespace mspipe::synthetic {

struct CameraEffectsOptions {
  bool noise = true;
  double read_noise_dn = 1.5;     ///< std of the signal-independent noise, 8-bit levels
  double shot_noise_gain = 0.12;  ///< photon noise: variance = gain x level (8-bit levels)
  bool motion_blur = true;
  double exposure_s = 1.0 / 60.0;  ///< shutter time: the camera's motion over it blurs the image
  bool vignetting = true;
  double vignetting_strength = 0.35;  ///< fraction of the brightness lost in the image corners
  bool distortion = true;
  /// OpenCV's k1 k2 p1 p2 k3: barrel distortion of a moderately wide endoscope lens.
  std::vector<double> distortion_coefficients{-0.20, 0.05, 0.0005, -0.0003, 0.0};
  bool auto_exposure = true;
  double exposure_target = 110;    ///< mean grey level the auto-exposure aims at
  double exposure_strength = 0.7;  ///< 0: fixed gain; 1: the target is met exactly
  double exposure_hunting = 0.05;  ///< relative amplitude of the controller's slow oscillation
  double exposure_hunting_period_s = 7.0;
};

/// Projects a camera-frame point (z forward) through the pinhole and, when
/// the model has one, OpenCV's radial-tangential distortion k1 k2 p1 p2 [k3].
Eigen::Vector2d project_distorted(const CameraModel& camera, const Eigen::Vector3d& p);

class CameraEffects {
 public:
  /// `pinhole`: the ideal camera of the scene (no distortion).
  CameraEffects(const CameraEffectsOptions& options, const CameraModel& pinhole);
  const CameraEffectsOptions& options() const { return options_; }
  /// The pinhole camera to rasterise: with distortion, wider than the output
  /// so that every output pixel's ray is covered.
  const CameraModel& render_camera() const { return render_camera_; }
  /// The camera of the output images (the pinhole plus the distortion model).
  const CameraModel& output_camera() const { return output_camera_; }
  bool distorts() const { return options_.distortion; }

  /// Resamples an image of the render camera into the output camera
  /// (nearest: labels, masks, depth, whose values must stay exact; else bilinear).
  cv::Mat distort(const cv::Mat& rendered, bool nearest) const;

  /// Per-pixel displacement (px, CV_32FC2) of what pixel (u, v) shows over the
  /// shutter time: back-projected at `depth` (render camera) and projected
  /// through `T_before_now` (the camera at shutter opening from the one at its end).
  cv::Mat motion_flow(const cv::Mat& depth, const Eigen::Isometry3d& T_before_now) const;
  /// Averages the image along the flow (samples spaced at most one pixel apart).
  static void motion_blur(cv::Mat& image, const cv::Mat& flow);

  /// The auto-exposure gain for an image (its centre-weighted mean grey) at time t.
  double exposure_gain(const cv::Mat& image, double t) const;
  /// Gain, vignetting and noise on an 8-bit output image, in place; `seed` draws the noise.
  void expose(cv::Mat& image, double gain, std::uint64_t seed) const;
  /// The vignetting factor at output pixel (u, v) (1 without vignetting).
  double vignetting(double u, double v) const;

 private:
  CameraEffectsOptions options_;
  CameraModel render_camera_, output_camera_;
  cv::Mat map_x_, map_y_;  ///< output pixel -> render camera pixel
  cv::Mat vignette_;       ///< CV_32FC1 factor per output pixel
};

}  // namespace mspipe::synthetic
