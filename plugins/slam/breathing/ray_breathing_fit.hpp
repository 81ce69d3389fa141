// The breathing-motion model of eq. 7.1 fitted to what a monocular camera
// measures: rays. A monocular SLAM never sees a breathing point's position in
// one frame, only the ray through it from a camera whose pose the arm
// measures (thesis chapter 7.1: the scale and world of the map come from the
// kinematics). The point's rest position m_i, motion v_i = a_i u_i and phase
// phi_i, with the frequency w shared by every point, are what best fits all
// its rays:
//
//   P_i(t) = m_i + v_i sin(w t + phi_i),   observed as   x_ij ~ pi(T_j^-1 P_i(t_j))
//
// Steps (fit_breathing_model_from_rays):
//   1. each point's static position, triangulated from all its rays, and the
//      rays' perpendicular distances from it (what treating it as static leaves);
//   2. at each frequency of the band, each point's linear fit m + b sin + c cos
//      to its rays (9 unknowns, least squares on the rays' perpendicular
//      distances); the frequency is the peak of the summed reduction of those
//      distances (a periodogram of rays), refined by a parabola;
//   3. at that frequency a point breathes when its motion is significant
//      (`min_f_statistic`), removes at least `min_explained` of its static
//      residual, spans `min_cycles` and moves at least `min_amplitude`; its
//      direction and phase come from the rank-one part of (b, c);
//   4. a joint Levenberg-Marquardt fit (Ceres) of every breathing point's
//      m, v, phi and the shared w on the image residuals (normalised image
//      coordinates over each observation's sigma), with a Huber loss; static
//      points get their triangulated position refined the same way.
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
/// std::invalid_argument for invalid options or an observation whose sigma
/// or pose is not finite and positive.
BreathingModel fit_breathing_model_from_rays(const RayTracks& tracks, const RayBreathingFitOptions& options = {});

}  // namespace mspipe::slam
