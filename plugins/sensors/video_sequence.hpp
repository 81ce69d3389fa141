// Any video file OpenCV can read; timestamps from the container (or index / rate).
#pragma once

#include <filesystem>

#include <opencv2/videoio.hpp>

#include "frame_sequence.hpp"

namespace mspipe::sensors {

class VideoSequence : public FrameSequence {
 public:
  /// rate_hz <= 0: use the file's frame rate.
  VideoSequence(const std::filesystem::path& file, const CameraModel& camera, double rate_hz);
  /// Unknown in advance (a container's frame count is only an estimate): read to the end.
  std::size_t size() const override { return 0; }
  std::size_t estimated_count() const { return estimated_count_; }
  std::optional<Frame> read(std::size_t index) override;
  double rate_hz() const { return rate_; }

 private:
  std::filesystem::path file_;
  cv::VideoCapture capture_;
  CameraModel camera_;
  double rate_ = 0;
  bool rate_from_file_ = true;
  std::size_t estimated_count_ = 0, position_ = 0;
};

}  // namespace mspipe::sensors
