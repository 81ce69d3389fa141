// A depth frame as a labelled point cloud in its camera's frame: the
// intra-operative partial view a range sensor (or the synthetic scene's
// ground-truth depth) gives, optionally with added sensor-like noise.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/point_cloud.hpp"

namespace mspipe::registration {

struct DepthCloudOptions {
  int stride = 1;                  ///< every stride-th pixel in both directions
  double min_depth_m = 0.0;        ///< closer pixels are skipped
  double max_depth_m = 0.0;        ///< farther pixels are skipped; 0: no limit
  double noise_std_m = 0.0;        ///< Gaussian noise added to each coordinate
  std::uint64_t seed = 1;          ///< of the noise (deterministic)
  bool use_mask = true;            ///< skip pixels where the frame's mask is set (instruments)
  std::string output_unit = "mm";  ///< "mm" or "m"
  /// Validation: nullopt, or the field, its value and the violated bound.
  std::string validate() const;
};

/// Back-projects every valid depth pixel (finite, > 0, within the range, not
/// masked) through the frame's pinhole camera; colours from the image, labels
/// from the frame's labels when it has them. Frame "camera". Throws
/// std::invalid_argument for a frame without depth or camera model, or with
/// lens distortion (undistort first).
PointCloud depth_to_cloud(const Frame& frame, const DepthCloudOptions& options);

}  // namespace mspipe::registration
