// The synthetic endoscope: a deterministic, seeded CPU renderer of the
// laparoscopic scene with ground truth. Plain C++ (no stage API): configure an
// options struct, then render frame k (frames are independent of each other
// and of the order they are rendered in).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "camera_effects.hpp"
#include "catheter.hpp"
#include "depth_noise.hpp"
#include "endoscope_motion.hpp"
#include "instruments.hpp"
#include "interruptions.hpp"
#include "kinematic_noise.hpp"
#include "mspipe/payloads/camera_model.hpp"
#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/mesh.hpp"
#include "mspipe/payloads/point_cloud.hpp"
#include "mspipe/payloads/pose.hpp"
#include "rasterizer.hpp"
#include "real_texture.hpp"
#include "scene.hpp"
#include "shading.hpp"
#include "texture.hpp"

namespace mspipe::synthetic {

/// kIdeal: the scene as it was before the realistic effects, byte for byte
/// (old results stay reproducible); every realistic option is then ignored.
enum class Realism { kRealistic, kIdeal };

struct SyntheticEndoscopeOptions {
  int width = 640;  ///< colour image size, pixels
  int height = 480;
  double hfov_deg = 55.0;  ///< horizontal field of view (SARAScope RGB cameras), used when fx is 0
  double fx = 0.0;         ///< pixels; 0: from hfov_deg
  double fy = 0.0;         ///< pixels; 0: equal to fx
  double rate_hz = 30.0;   ///< frame k is stamped k / rate_hz
  std::uint64_t seed = 1;
  bool stereo = false;
  double baseline_m = 0.0215;  ///< right camera at +x of the left one (SARAScope: 21.5 mm)
  bool texture = true;         ///< false: flat organ colours
  bool specular = true;
  BreathingOptions breathing;  ///< off by default
  int instruments = 2;
  /// Lowest mean height of the instrument tips above the tissue (each draws
  /// its own in [this, this + 6 mm]); higher tips cover more of the view.
  double instrument_clearance_m = 0.008;
  double instrument_spread = 1.0;              ///< scales the tips' mean distance from the view's midline
  double kinematic_translation_std_m = 0.001;  ///< per-axis noise of the arm's camera pose
  double kinematic_rotation_std_deg = 0.2;     ///< per-axis (rotation vector) noise
  bool tof = true;
  double tof_noise_std_m = 0.001;
  double tof_min_range_m = 0.05;  ///< SARAScope depth sensor working distance 50-4000 mm
  double tof_max_range_m = 4.0;
  int gt_points = 2000;  ///< size of the ground-truth vertex subset
  RcmMotionOptions motion;
  CatheterOptions catheter;          ///< off by default
  InterruptionOptions interruption;  ///< none by default; kept with realism kIdeal (a scenario, not a look)

  Realism realism = Realism::kRealistic;
  RealTextureOptions real_texture;       ///< tissue from real frames (else the procedural texture)
  ShadingOptions shading;                ///< per-pixel light on the endoscope's tip, highlights, shadows
  CameraEffectsOptions camera_effects;   ///< noise, motion blur, vignetting, distortion, auto-exposure
  DepthNoiseOptions depth_noise;         ///< RGB-D and ToF measurement noise
  KinematicBiasOptions kinematic_bias;   ///< drifting bias on `kinematics`, nominal published covariance
  RealisticToolOptions realistic_tools;  ///< instruments' look and paths

  /// Every realistic effect switched off (what realism kIdeal means).
  void switch_off_realism();
  /// The ideal scene's options (realism kIdeal), for results that must stay as they were.
  static SyntheticEndoscopeOptions ideal() {
    SyntheticEndoscopeOptions o;
    o.realism = Realism::kIdeal;
    return o;
  }
};

/// Everything one frame produces.
struct SyntheticSample {
  Frame frame;  ///< image, depth (the RGB-D measurement: noisy with depth noise), labels, mask, (right), camera models
  cv::Mat depth_truth;  ///< the exact depth of `frame.image`'s pixels (the same buffer when depth is not noisy)
  /// ToF depth only (224x171); `T_left_right` holds the ToF camera's pose in
  /// the colour (left) camera's frame. Empty when ToF is off.
  Frame tof;
  CameraPose groundtruth;                 ///< T_world_camera of the left camera
  CameraPose kinematics;                  ///< the same, as the arm reports it (noisy)
  PointCloud points;                      ///< deformed world positions of the fixed vertex subset
  std::optional<CatheterTruth> catheter;  ///< with the catheter on: its marked segment and the surgeon's tool
};

class SyntheticEndoscope {
 public:
  explicit SyntheticEndoscope(const SyntheticEndoscopeOptions& options);

  /// Renders frame k.
  SyntheticSample render(std::uint64_t k) const;

  double timestamp(std::uint64_t k) const { return static_cast<double>(k) / options_.rate_hz; }
  /// Whether frame k reaches the consumer (dropped frames, a low rate: frame_delivered).
  bool delivered(std::uint64_t k) const {
    return frame_delivered(options_.interruption, k, timestamp(k), options_.rate_hz);
  }
  /// The phase noise e of frame k (0 when the std is 0).
  double phase_noise(std::uint64_t k) const;
  Eigen::Isometry3d groundtruth_pose(std::uint64_t k) const { return motion_.pose(timestamp(k)); }
  Eigen::Isometry3d groundtruth_pose_at(double t) const { return motion_.pose(t); }
  CameraPose kinematic_pose(std::uint64_t k) const;

  /// The undeformed scene (the pre-operative model), world frame, unit m.
  const TriangleMesh& preoperative_mesh() const { return mesh_; }
  /// The vertex ids (into the mesh) of the `points` output, the same every frame.
  const std::vector<int>& gt_point_ids() const { return gt_ids_; }

  /// The colour camera as its frames report it (with the lens distortion when on).
  const CameraModel& camera() const { return effects_ ? effects_->output_camera() : camera_; }
  /// Where the tissue texture came from: "procedural", or "real: N frames from SOURCE" (with why when it fell back).
  const std::string& texture_source() const { return texture_source_; }
  bool real_texture() const { return real_texture_; }
  const CameraModel& tof_camera() const { return tof_camera_; }
  /// The ToF camera's pose in the colour camera's frame (fixed).
  const Eigen::Isometry3d& T_colour_tof() const { return T_colour_tof_; }
  Eigen::Isometry3d T_left_right() const;
  const Scene& scene() const { return scene_; }
  const RcmMotion& motion() const { return motion_; }
  const Instruments& instruments() const { return instruments_; }
  /// The catheter and the surgeon's tool, when `options.catheter.enabled`.
  const std::optional<Catheter>& catheter() const { return catheter_; }
  /// Its ground truth at frame k (std::nullopt when the catheter is off).
  std::optional<CatheterTruth> catheter_truth(std::uint64_t k) const;
  const SyntheticEndoscopeOptions& options() const { return options_; }

  /// Table 7.1 id written for instrument pixels.
  int instrument_label() const { return instrument_label_; }
  /// Table 7.1 id written for catheter pixels.
  int catheter_label() const { return catheter_label_; }

 private:
  struct World;  // the geometry of one instant
  void build_world(std::uint64_t k, World& world) const;
  void render_colour(const World& world, const Eigen::Isometry3d& T_world_camera, const CameraModel& camera,
                     cv::Mat& image, cv::Mat* depth, cv::Mat* labels, cv::Mat* mask) const;
  /// The realistic path: per-pixel light (or the ideal shading), then the
  /// camera effects; T_open is the camera at shutter opening (motion blur),
  /// `specular` gets the highlight (0-1) per output pixel.
  void render_realistic(const World& world, const Eigen::Isometry3d& T_world_camera, const Eigen::Isometry3d& T_open,
                        double t, std::uint64_t noise_seed, cv::Mat& image, cv::Mat& depth, cv::Mat* labels,
                        cv::Mat* mask, cv::Mat* specular) const;
  /// Shades a realistic image: per-pixel light and shadows.
  void shade_pixels(const World& world, const Eigen::Isometry3d& T_world_camera, const CameraModel& camera,
                    cv::Mat& image, cv::Mat& depth, cv::Mat* labels, cv::Mat* mask, cv::Mat* specular) const;
  Eigen::Vector3f tool_albedo(const World& world, std::size_t vertex_a, std::size_t vertex_b, std::size_t vertex_c,
                              float w0, float w1, float w2, std::uint8_t material, SurfaceLook& look) const;
  cv::Mat render_tof(const World& world, const Eigen::Isometry3d& T_world_camera, std::uint64_t k) const;

  SyntheticEndoscopeOptions options_;
  Scene scene_;
  // Before texture_: its construction sets them.
  std::string texture_source_ = "procedural";
  bool real_texture_ = false;
  TissueTexture texture_;
  RcmMotion motion_;
  Instruments instruments_;
  std::optional<Catheter> catheter_;
  CameraModel camera_, tof_camera_;
  Eigen::Isometry3d T_colour_tof_ = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector2f> tissue_uv_;
  std::vector<Eigen::Vector3f> tissue_albedo_;  ///< texture colour at each vertex (BGR)
  std::vector<int> gt_ids_;
  TriangleMesh mesh_;                     ///< the scene's mesh with texture colours
  std::optional<CameraEffects> effects_;  ///< realistic camera (any camera effect on)
  std::optional<KinematicBias> kinematic_bias_;
  int instrument_label_ = 1;
  int catheter_label_ = 8;
};

}  // namespace mspipe::synthetic
