#include "video_sequence.hpp"

#include "mspipe/error.hpp"

namespace mspipe::sensors {

VideoSequence::VideoSequence(const std::filesystem::path& file, const CameraModel& camera, double rate_hz)
    : file_(file), camera_(camera) {
  if (!std::filesystem::exists(file)) throw DataError(file.string(), "no such video file");
  if (!capture_.open(file.string())) throw DataError(file.string(), "OpenCV cannot open this video");
  rate_from_file_ = rate_hz <= 0;
  rate_ = rate_hz > 0 ? rate_hz : capture_.get(cv::CAP_PROP_FPS);
  if (!(rate_ > 0)) rate_ = 30.0;
  const double n = capture_.get(cv::CAP_PROP_FRAME_COUNT);
  estimated_count_ = n > 0 ? static_cast<std::size_t>(n) : 0;  // a hint only: frames are read to the end
}

std::optional<Frame> VideoSequence::read(std::size_t index) {
  while (position_ < index) {  // skip unselected frames without decoding them fully
    if (!capture_.grab()) return std::nullopt;
    ++position_;
  }
  Frame f;
  if (!capture_.read(f.image) || f.image.empty()) return std::nullopt;
  ++position_;
  // The container's timestamp when it has one (variable frame rates), else index / rate.
  const double ms = capture_.get(cv::CAP_PROP_POS_MSEC);
  f.timestamp = ms > 0 && rate_from_file_ ? ms * 1e-3 : static_cast<double>(index) / rate_;
  f.source = file_.string() + "#" + std::to_string(index);
  f.camera = camera_;
  f.camera.width = f.image.cols;
  f.camera.height = f.image.rows;
  return f;
}

}  // namespace mspipe::sensors
