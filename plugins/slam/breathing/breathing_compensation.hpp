// Breathing compensation inside the SLAM (thesis section 7.1): while tracking,
// the tracked map points' positions in the robot's world are recorded frame by
// frame; every few seconds the breathing model (breathing_model.hpp, eq. 7.1)
// is fitted to these tracks and installed in the map: each modelled point gets
// its rest position and its periodic motion, points created later the motion
// of their neighbourhood (point_motion.hpp). From then on tracking, the
// projection searches, triangulation and local BA use every point where it is
// at the frame's (keyframe's) time.
//
// Why the measured camera pose: when the whole tissue in view breathes, a
// monocular SLAM cannot tell it from camera motion (the map rides with the
// tissue; the camera's error is the breathing). The robot's kinematics measure
// the camera independently of the tissue, so a point's camera-frame position
// (the SLAM's relative geometry, T_cw X) placed with the measured pose is
// where the tissue is in the world at that time. The kinematic noise (about
// 1 mm per frame, uncorrelated with breathing) averages out over the hundreds
// of samples of the fit. With depth (stereo, RGB-D) a point's camera-frame
// position is measured in every frame; a monocular camera measures only the
// ray through it, so there each observation is recorded as a ray from the
// measured camera pose and the model is fitted to the rays
// (ray_breathing_fit.hpp, options `from_rays`).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "breathing/breathing_model.hpp"
#include "breathing/ray_breathing_fit.hpp"
#include "geometry/sim3.hpp"
#include "tracking/map.hpp"

namespace mspipe::slam {

struct BreathingCompensationOptions {
  bool enabled = false;
  /// The first fit waits until the recorded tracks span this long (s), > 0.
  /// A breathing point needs model.min_cycles cycles: 5 s is 1.25 cycles at 15 breaths/min.
  double fit_after_s = 5.0;
  /// Then the model is refitted with every sample this often (s), > 0.
  double refit_every_s = 2.0;
  /// Samples older than this are forgotten (s), >= fit_after_s.
  double history_s = 60.0;
  /// A point created after a fit takes the motion of this many nearest modelled points, >= 1.
  int field_neighbours = 8;
  /// The measured camera poses are smoothed over +-this window (s) before use: the arm moves
  /// smoothly, its measurement noise does not, and breathing is not in it at all. A local
  /// linear fit in time of the positions and rotation vectors; 0 disables, >= 0.
  double kinematic_smoothing_s = 0.5;
  /// The fit's options. Default min_cycles 0.5: with the frequency shared by all points, half a
  /// cycle fixes a point's amplitude and phase, and most points stay in view for less than a cycle.
  BreathingModelOptions model = default_model_options();
  static BreathingModelOptions default_model_options() {
    BreathingModelOptions o;
    o.min_cycles = 0.5;
    return o;
  }
  /// Fit to the observations' rays (monocular: ray_breathing_fit.hpp, options `rays`) instead of
  /// their depth-measured positions (`model`). The SLAM sets it from its mode.
  bool from_rays = false;
  /// The arm's pose noise per axis when record() is not told it (from_rays): >= 0; 0 takes the
  /// poses as exact (no per-frame correction).
  double arm_translation_sigma_m = 1e-3;
  double arm_rotation_sigma_deg = 0.2;
  /// The ray fit's options (from_rays). Default min_cycles 0.5, as for `model`.
  RayBreathingFitOptions rays = default_ray_options();
  static RayBreathingFitOptions default_ray_options() {
    RayBreathingFitOptions o;
    o.min_cycles = 0.5;
    return o;
  }
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

/// The state of the compensation after a fit (for metrics and the output files).
struct BreathingCompensationReport {
  int fits = 0;                       ///< fits that produced a valid model
  int attempts = 0;                   ///< fits tried
  double fit_ms_total = 0.0;          ///< time spent fitting
  double first_fit_time_s = -1;       ///< frame time of the first valid model; -1: none yet
  int compensated_points = 0;         ///< map points given a motion by the last fit (modelled or interpolated)
  double world_shift_m = 0.0;         ///< how far the last valid fit's world alignment moved the map's origin
  double first_world_shift_m = -1.0;  ///< the same for the first valid fit; -1: none yet
  /// One line per fit: its time, and the model's rate and points or why it was not valid.
  std::vector<std::string> log;
};

class BreathingCompensator {
 public:
  /// Throws std::invalid_argument naming the field for invalid options.
  explicit BreathingCompensator(const BreathingCompensationOptions& options);

  /// Records frame `frame` (its time, tracked points and their features'
  /// depths): for each tracked point (not an outlier) with a measured depth,
  /// its camera-frame position from that depth, placed in the world with the
  /// measured camera pose; with `from_rays`, for each tracked point its
  /// feature's ray (undistorted normalised coordinates, and their sigma from
  /// the pyramid level) from the measured pose. Without from_rays, points
  /// without depth are not recorded: a monocular SLAM's camera-frame point
  /// T_cw X carries the camera's error, which under breathing is the
  /// tissue's common motion, the same for every point, so the per-point
  /// motion is not observable from it (the ray is). `scale`: the map's
  /// current total scale (1 with depth; rays do not depend on it). Hold the map lock.
  /// `translation_sigma` (map units) and `rotation_sigma_rad`: the measured
  /// pose's noise per axis (from rays, each frame's pose is corrected within
  /// it: ray_breathing_fit.hpp, RayFrame); 0: the options' arm_* values.
  void record(const SlamFrame& frame, const Eigen::Isometry3d& T_world_camera_measured, double scale,
              double translation_sigma = 0.0, double rotation_sigma_rad = 0.0);
  /// Whether a (re)fit is due at time t.
  bool due(double t) const;
  /// Fits the model to the recorded tracks. When it is valid, returns the
  /// rigid transform that takes the map's world onto the measured poses'
  /// world, estimated from the breathing points' positions in the map against
  /// their fitted centres (identity with fewer than 20 of them); the caller
  /// moves the map and its frames by it (Tracker::apply_world_transform) and
  /// then calls install(). Why: the map's world is the first measured pose,
  /// with its noise and the tissue's phase at that time, so it is millimetres
  /// off the world in which the centres are fitted; installing the centres
  /// beside the other points' map positions would put two worlds in one map
  /// (measured: a common 2 mm shift of the modelled points at every fit, and
  /// the tracking error rising again between fits). With rays the transform
  /// is a similarity: the monocular map's scale is an estimate, the rays'
  /// centres are in the arm's metric world. nullopt: no valid model
  /// (the previous one stays installed). Hold the map lock.
  std::optional<Sim3> fit(const Map& map, double t, double scale);
  /// Installs the model of the last fit() in `map` (Map::set_motion). Hold
  /// the map lock. Throws std::logic_error without a fit() that returned a transform.
  void install(Map& map);

  /// The last valid model (valid = false before the first).
  const BreathingModel& model() const { return model_; }
  /// The recorded tracks in the current map scale (for the plot of measured against fitted motion).
  /// With rays, each observation's point is the one on its ray nearest where the last valid model
  /// puts the point at that time (a point the model does not know: nearest its static position).
  BreathingTracks tracks(double scale) const;
  const BreathingCompensationReport& report() const { return report_; }
  const BreathingCompensationOptions& options() const { return options_; }

 private:
  struct FrameSample {
    double t = 0.0;
    Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
    double scale = 1.0;
    double translation_sigma = 0.0, rotation_sigma_rad = 0.0;  // from_rays: the pose's noise; 0: exact
  };
  struct PointSample {
    std::size_t frame = 0;  // into frames_
    /// The camera-frame position (depth), or with from_rays the ray's direction (xn, 1).
    Eigen::Vector3d camera_point = Eigen::Vector3d::Zero();
    double sigma = 0.0;  // from_rays: xn's standard deviation
  };
  /// The rays from the smoothed poses, and (with the arm's noise known) each frame's measured pose.
  RayTracks ray_tracks(std::vector<RayFrame>* frames = nullptr) const;
  void forget_before(double t);
  /// The measured pose of frame k smoothed over kinematic_smoothing_s (see the option).
  Eigen::Isometry3d smoothed_pose(std::size_t k) const;

  BreathingCompensationOptions options_;
  std::vector<FrameSample> frames_;
  std::size_t first_frame_ = 0;  // frames before it are forgotten
  std::map<std::uint64_t, std::vector<PointSample>> samples_;
  double last_fit_t_ = -1.0;
  double pending_t_ = -1.0;  // time of the fit waiting for install(); -1: none
  BreathingModel pending_;   // its model
  /// and, per point of its data, how long its observations span (s)
  std::map<std::uint64_t, double> pending_spans_;
  BreathingModel model_;
  BreathingCompensationReport report_;
};

}  // namespace mspipe::slam
