// Depth measurement noise of RGB-D and ToF sensors: a std that grows with
// depth, dropouts at depth edges (mixed returns there are rejected by real
// sensors), holes where a specular highlight saturates the sensor, and a few
// random holes. Only measurements get it: the generator's depth truth stays exact.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <random>

namespace mspipe::synthetic {

struct DepthNoiseModel {
  double std_at_reference_m = 0.0005;  ///< std at `reference_depth_m`
  double reference_depth_m = 0.07;
  /// std(z) = std_at_reference * (z / reference)^exponent: 2 for triangulating
  /// (stereo, structured light) sensors, about 1 for ToF.
  double exponent = 2.0;
  double edge_jump_m = 0.004;       ///< a neighbour this much nearer or farther marks a depth edge
  double edge_dropout = 0.7;        ///< probability that a depth-edge pixel is dropped
  double specular_threshold = 0.5;  ///< specular intensity (0-1) above which the pixel is a hole
  double hole_fraction = 0.002;     ///< fraction of other pixels dropped at random
};

struct DepthNoiseOptions {
  bool enabled = true;   ///< false: exact RGB-D depth and the ideal scene's white ToF noise
  DepthNoiseModel rgbd;  ///< of `frames.depth` (a triangulating sensor)
  /// Of the ToF depth: std proportional to depth (ToF phase noise); its std at
  /// the reference depth is SyntheticEndoscopeOptions::tof_noise_std_m.
  DepthNoiseModel tof{0.0, 0.07, 1.0, 0.004, 0.85, 0.5, 0.004};
};

/// std of the noise at depth z (m).
double depth_noise_std(const DepthNoiseModel& model, double z);

/// Applies the model to `depth` (CV_32FC1, 0 = none) in place. `specular`
/// (CV_32FC1 of the same size, 0-1) may be empty. Deterministic for a given rng state.
void apply_depth_noise(cv::Mat& depth, const cv::Mat& specular, const DepthNoiseModel& model, std::mt19937_64& rng);

}  // namespace mspipe::synthetic
