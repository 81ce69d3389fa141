// A folder (or glob) of images, mono or left/right pairs. Timestamps come from
// the file names (the numeric part of the stem, in a given unit, as EuRoC's
// nanosecond names) or from a fixed rate.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "frame_sequence.hpp"

namespace mspipe::sensors {

/// Files matching `pattern`: a folder (every image in it) or a path whose file
/// name holds '*' and '?' wildcards. Sorted naturally (frame2 before frame10).
std::vector<std::filesystem::path> list_images(const std::string& pattern);

struct ImageSequenceOptions {
  std::string left;                 ///< folder or glob
  std::string right;                ///< folder or glob for the right images ("" mono)
  std::string timestamps = "rate";  ///< "rate" or "names"
  double rate_hz = 30.0;
  double name_unit_s = 1e-9;  ///< seconds per unit of the number in a file name
  CameraModel camera, camera_right;
  Eigen::Isometry3d T_left_right = Eigen::Isometry3d::Identity();
};

class ImageSequence : public FrameSequence {
 public:
  explicit ImageSequence(const ImageSequenceOptions& options);
  std::size_t size() const override { return left_.size(); }
  std::optional<Frame> read(std::size_t index) override;
  double timestamp(std::size_t index) const;

 private:
  ImageSequenceOptions options_;
  std::vector<std::filesystem::path> left_, right_;
};

}  // namespace mspipe::sensors
