// The breathing-motion model of eq. 7.1 fitted to what a monocular camera
// measures: rays. A monocular SLAM never sees a breathing point's position in
// one frame, only the ray through it from a camera whose pose the arm
// measures (thesis chapter 7.1: the scale and world of the map come from the
// kinematics). The point's rest position m_i and motion v_i = a_i u_i, with
// the frequency w and phase phi shared by every point, are what best fits all
// its rays (the phase phi shared by every point too, as the rate: eq. 7.1):
//
//   P_i(t) = m_i + v_i sin(w t + phi),   observed as   x_ij ~ pi(T_j^-1 P_i(t_j))
//
// Steps (fit_breathing_model_from_rays):
//   1. each point's static position, triangulated from all its rays, and the
//      rays' perpendicular distances from it (what treating it as static leaves);
//   2. at each frequency of the band and phase, each point's linear fit
//      m + v sin(w t + phi) to its rays (6 unknowns, least squares on the
//      rays' perpendicular distances); the frequency and phase are the peak
//      of the summed reduction of those distances (a periodogram of rays),
//      refined by parabolas;
//   3. at that frequency and phase each point's motion v and rest m; it breathes
//      when its motion is significant (`min_f_statistic`), removes at least
//      `min_explained` of its static residual, spans `min_cycles` and moves
//      at least `min_amplitude`;
//   4. a joint Levenberg-Marquardt fit (Ceres) of every breathing point's
//      m and v and the shared w and phi on the image residuals (normalised
//      image coordinates over each observation's sigma), with a Huber loss;
//      static points get their triangulated position refined the same way;
//      with the frames' measured poses (RayFrame), each frame's pose too,
//      within its measurement's noise.
// The result is a BreathingModel (breathing_model.hpp), usable wherever the
// model fitted to 3-D tracks (stereo, RGB-D) is.
//
// Positions in map units (metres with kinematic scale); times in seconds.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "breathing/breathing_model.hpp"

namespace mspipe::slam {

/// One observation of a point: the ray from a camera with a known pose.
struct RayObservation {
  double t = 0.0;                                                    ///< s
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();  ///< the camera's pose (the arm's, in the map)
  Eigen::Vector2d xn = Eigen::Vector2d::Zero();  ///< undistorted normalised image coordinates (x/z, y/z)
  double sigma = 1e-3;                           ///< xn's standard deviation (pixels over focal length), > 0
  /// The frame (index into the fit's RayFrame list) this pose belongs to: the
  /// joint fit corrects each frame's pose within its measurement's noise.
  /// -1: the pose is exact. Observations of one frame share its pose.
  int frame = -1;
};

/// A frame's pose as the arm measured it, with its noise. Why: an arm's pose
/// is off by about a millimetre per frame, six pixels at endoscope range,
/// more than the breathing moves a point across its ray; smoothing in time
/// leaves a slow error of the same size that shrinks the fitted motion (by a
/// third, measured on the synthetic scene). The image pins each frame's pose
/// to the tissue, the arm's measurements pin the world: the joint fit takes
/// both, and the breathing is what is common to the rays and not a pose error.
struct RayFrame {
  Eigen::Isometry3d T_world_camera_measured = Eigen::Isometry3d::Identity();
  double translation_sigma = 1e-3;     ///< per axis (map units), > 0
  double rotation_sigma_rad = 3.5e-3;  ///< per axis (rotation vector), > 0
};

/// Observations by point id (a map point id), any order of time.
using RayTracks = std::map<std::uint64_t, std::vector<RayObservation>>;

struct RayBreathingFitOptions {
  double min_frequency_hz = 0.1;  ///< the band searched (6-36 breaths per minute), > 0
  double max_frequency_hz = 0.6;  ///< > min_frequency_hz
  /// The fitted frequency stays within this fraction of the periodogram's peak (and in the band), (0, 1].
  double frequency_margin = 0.2;
  int min_observations = 20;  ///< points seen fewer times are not analysed, >= 10
  /// Rays whose directions span less than this (deg, the largest angle from
  /// their mean) cannot place a point in depth: it is not analysed. > 0.
  double min_ray_spread_deg = 1.0;
  double min_cycles = 1.0;  ///< a breathing point's observations span at least this many cycles, > 0
  /// A breathing point's motion is significant: the F statistic of its six
  /// parameters (the drop of the rays' squared perpendicular distances from
  /// the static position, per parameter, over what the fit leaves per degree
  /// of freedom) at least this, >= 0. Static tissue scores about 1 (F(6, n)
  /// exceeds 4.5 once in 10^4), so that 10 misses almost nothing real; a
  /// fraction of the motion (as the 3-D model's min_explained) would refuse a
  /// millimetre's motion seen through a noisy arm's poses.
  double min_f_statistic = 10.0;
  /// And removes at least this fraction of those distances, [0, 1).
  double min_explained = 0.1;
  double min_amplitude = 0.0;  ///< and has at least this amplitude (map units), >= 0
  /// With the frames' poses corrected (RayFrame): and moves more than this
  /// many standard deviations of the motion common to all points that the
  /// arm's noise leaves undetermined (sigma sqrt(2 / frames); 0.08 mm for 1 mm
  /// per frame over 300 frames: every point, a static one too, shows that
  /// much), >= 0.
  double common_motion_sigmas = 3.0;
  /// Huber loss at this many observation sigmas (0: least squares), >= 0.
  double huber_sigmas = 3.0;
  int max_iterations = 50;  ///< Levenberg-Marquardt iterations, >= 1
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

/// Fits the model to the rays. Never throws for data: a model without
/// breathing points (valid = false, `reason` says why) when none moves
/// periodically in the band; its static points still carry their
/// triangulated positions. In the result, a point's `rms` and the model's
/// residual_rms_3d / static_rms_3d are RMS perpendicular distances (map
/// units) of its rays from the predicted / the static position; residual_rms
/// is the RMS image residual in observation sigmas. Throws
/// std::invalid_argument for invalid options, an observation whose sigma
/// or pose is not finite and positive or whose frame is not in `frames`, or
/// a frame whose sigmas are not positive. With `frames`, the observations'
/// poses are where each frame's pose starts (for instance the measured poses
/// smoothed in time) and the joint fit moves it, within the frame's sigmas
/// of its measured pose, to where its rays agree.
BreathingModel fit_breathing_model_from_rays(const RayTracks& tracks, const RayBreathingFitOptions& options = {},
                                             const std::vector<RayFrame>& frames = {});

}  // namespace mspipe::slam
