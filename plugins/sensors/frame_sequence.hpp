// A recorded stream of frames (a dataset on disk, a video file), read in
// increasing index order. Each dataset reader implements it as a plain class,
// testable without the framework; SequenceSource turns any of them into a
// source stage with the common options (selection, pacing, undistortion).
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "mspipe/params.hpp"
#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/pose.hpp"
#include "mspipe/stage.hpp"

namespace mspipe::sensors {

class FrameSequence {
 public:
  virtual ~FrameSequence() = default;
  /// Frames available; 0 when unknown in advance (some videos).
  virtual std::size_t size() const = 0;
  /// Frame `index` (indexes only increase between calls); nothing past the end.
  /// Throws DataError naming the file for unreadable data.
  virtual std::optional<Frame> read(std::size_t index) = 0;
  /// Ground truth in the camera frame (camera-to-world), when the dataset has it.
  virtual std::optional<Trajectory> groundtruth() const { return std::nullopt; }
};

/// The options every dataset source shares.
struct SourceOptions {
  std::size_t first = 0;
  long long last = -1;  ///< inclusive; -1: to the end
  std::size_t stride = 1;
  bool realtime = false;    ///< pace frames by their timestamps
  std::string calibration;  ///< calibration YAML to undistort/rectify with ("" none)
  bool undistort = false;   ///< undistort (stereo: rectify) with the dataset's own camera models

  /// Whether source index `i` is selected / the last to consider.
  bool selected(std::size_t i) const { return i >= first && (i - first) % stride == 0; }
  bool past_end(std::size_t i, std::size_t size) const {
    return (last >= 0 && static_cast<long long>(i) > last) || (size > 0 && i >= size);
  }
  std::size_t expected_count(std::size_t size) const;
};

/// Adds first/last/stride/realtime/calibration/undistort to a source's spec.
StageSpec& add_source_params(StageSpec& spec);
SourceOptions read_source_options(const Params& params);

}  // namespace mspipe::sensors
