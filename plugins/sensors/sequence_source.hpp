// The stage adapter shared by every dataset source: ports `frames` and
// `groundtruth`, the common options, undistortion/rectification and pacing.
#pragma once

#include <chrono>
#include <memory>

#include "frame_sequence.hpp"
#include "mspipe/realtime_pacer.hpp"
#include "rectifier.hpp"

namespace mspipe::sensors {

/// Optional pinhole intrinsics parameters fx, fy, cx, cy (pixels).
StageSpec& add_intrinsics_params(StageSpec& spec);
/// The intrinsics when fx is given (all four then required), else nothing.
std::optional<CameraModel> read_intrinsics(const Params& params);

class SequenceSource : public Stage {
 public:
  /// Ports and common parameters; a reader adds its own parameters.
  static StageSpec base_spec(const std::string& type, const std::string& summary);

  void configure(const Params& params) final;
  Flow process(const Inputs& in, Outputs& out) final;

 protected:
  /// Opens the dataset from the reader's own parameters.
  virtual std::unique_ptr<FrameSequence> open(const Params& params) = 0;

 private:
  std::unique_ptr<FrameSequence> sequence_;
  SourceOptions options_;
  std::optional<Rectifier> rectifier_;
  bool rectifier_from_data_ = false;
  std::size_t next_ = 0, emitted_ = 0;
  bool groundtruth_sent_ = false;
  RealtimePacer pacer_;
};

}  // namespace mspipe::sensors
