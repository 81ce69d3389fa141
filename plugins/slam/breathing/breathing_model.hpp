// The breathing-motion model of the thesis's section 7.1 (eq. 7.1): tissue
// points that move periodically share one respiration frequency, each moving
// along its own direction with its own mean level, amplitude and phase:
//
//   P_i(t) = m_i + u_i (C_i + a_i sin(w t + phi_i))
//
// m_i is the centroid of point i's track and u_i its principal direction (PCA
// of the track). w starts from the peak of the summed periodograms of the
// tracks in a bounded band; then w (shared, bounded) and every C_i, a_i,
// phi_i are fitted together by Levenberg-Marquardt (Ceres). With the model the
// SLAM predicts where a breathing map point is at a frame's time instead of
// rejecting the tissue as dynamic.
//
// Positions are in map units (metres with kinematic scale); times in seconds.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace mspipe::slam {

/// One point's measured positions over time (same length, any order of time).
struct BreathingTrack {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> p;
  void add(double time, const Eigen::Vector3d& position) {
    t.push_back(time);
    p.push_back(position);
  }
};

/// Tracks by point id (a map point id).
using BreathingTracks = std::map<std::uint64_t, BreathingTrack>;

struct BreathingModelOptions {
  double min_frequency_hz = 0.1;  ///< the band the frequency is searched in (6-36 breaths/min), > 0
  double max_frequency_hz = 0.6;  ///< > min_frequency_hz
  /// The fitted frequency stays within this fraction of the periodogram peak (and inside the band), (0, 1].
  double frequency_margin = 0.2;
  int min_samples = 20;  ///< tracks with fewer samples are not analysed, >= 5
  /// A breathing point's track spans at least this many cycles, > 0.
  double min_cycles = 1.0;
  /// A breathing point's sinusoid explains at least this fraction of its motion
  /// along its direction (R^2), [0, 1).
  double min_explained = 0.5;
  double min_amplitude = 0.0;  ///< and has at least this amplitude (map units), >= 0
  /// Huber loss at 3 noise sigmas per sample, by iteratively reweighted
  /// Levenberg-Marquardt (SLAM map corrections make jumps in the tracks).
  bool robust_loss = true;
  int max_iterations = 100;  ///< Levenberg-Marquardt iterations, >= 1
  /// Empty when valid, else a message naming the field, its value and the bound.
  std::string validate() const;
};

struct BreathingPoint {
  std::uint64_t id = 0;
  bool breathing = false;                                ///< classified periodic; the others are static at `centre`
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();      ///< m_i + u_i C_i (breathing) or the track's mean
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  ///< u_i (unit; first principal axis of the track)
  double amplitude = 0.0;                                ///< a_i >= 0 (map units)
  double phase = 0.0;                                    ///< phi_i in (-pi, pi], for absolute time t
  double explained = 0.0;                                ///< R^2 of the sinusoid along u_i
  double rms = 0.0;                                      ///< 3-D RMS of the measured minus predicted positions
  int samples = 0;
};

struct BreathingModel {
  bool valid = false;         ///< at least one breathing point was fitted
  std::string reason;         ///< why not, when not valid
  double frequency_hz = 0.0;  ///< the fitted common frequency w / 2 pi
  double periodogram_peak_hz = 0.0;
  std::vector<BreathingPoint> points;  ///< every analysed point, by id
  int breathing_points = 0;
  double residual_rms = 0.0;     ///< breathing points: RMS along u_i of the fit's residuals
  double residual_rms_3d = 0.0;  ///< breathing points: 3-D RMS of measured minus predicted
  double static_rms_3d = 0.0;    ///< the same points treated as static (around their mean): what the model removes
  int iterations = 0;            ///< Levenberg-Marquardt iterations used (over the reweighting rounds)

  double rate_per_minute() const { return 60.0 * frequency_hz; }
  const BreathingPoint* find(std::uint64_t id) const;
  /// Where point `id` is at time t (a static point: its centre); nothing for an unknown id.
  std::optional<Eigen::Vector3d> predict(std::uint64_t id, double t) const;
  /// The displacement along u_i from the point's centre at time t.
  double displacement(const BreathingPoint& point, double t) const;
};

/// `a` wrapped into (-pi, pi], the range of BreathingPoint::phase (both fits use it).
double wrap_phase(double a);

/// Fits the model to `tracks`. Never throws for data: a model with no
/// breathing points (valid = false, `reason` says why) when none moves
/// periodically in the band. Throws std::invalid_argument for invalid options.
BreathingModel fit_breathing_model(const BreathingTracks& tracks, const BreathingModelOptions& options = {});

/// The measured motion of up to `max_points` breathing points (largest
/// amplitudes first) along their directions against the fitted sinusoid, one
/// panel each, like the thesis's Fig. 7.1c (measured: blue dots; fit: red line).
cv::Mat render_breathing_plot(const BreathingModel& model, const BreathingTracks& tracks, int max_points = 4,
                              cv::Size size = cv::Size(900, 700));

/// render_breathing_plot() written to `path` (PNG); throws std::runtime_error naming the path when it cannot be
/// written.
void write_breathing_plot(const std::string& path, const BreathingModel& model, const BreathingTracks& tracks,
                          int max_points = 4);

/// The model as YAML: rate, frequency, residuals and every point (id,
/// breathing, centre, direction, amplitude, phase, explained, rms), written
/// through a temporary file renamed when complete. Throws std::runtime_error
/// naming the path when it cannot be written.
void write_breathing_model(const std::string& path, const BreathingModel& model);

}  // namespace mspipe::slam
