#include "frame_recorder.hpp"

#include <unistd.h>

#include <cstdio>

#include <opencv2/imgcodecs.hpp>

#include "mspipe/error.hpp"
#include "mspipe/io/tum.hpp"

namespace mspipe::sensors {

namespace fs = std::filesystem;

FrameRecorder::FrameRecorder(fs::path folder, RecorderOptions options)
    : final_(std::move(folder)), options_(std::move(options)) {
  if (final_.filename().empty()) final_ = final_.parent_path();  // "rec/" names the folder "rec"
  if (final_.filename().empty()) throw Error("sensors.record needs a folder name, got '" + final_.string() + "'");
  temp_ = final_.parent_path() / ("." + final_.filename().string() + ".partial-" + std::to_string(::getpid()));
  fs::remove_all(temp_);
  fs::create_directories(temp_);
  meta_.source = options_.source;
  meta_.depth_scale = options_.depth_scale;
}

FrameRecorder::~FrameRecorder() {
  if (!finished_) {
    std::error_code ec;
    fs::remove_all(temp_, ec);
  }
}

std::ofstream& FrameRecorder::list(const std::string& name) {
  auto& slot = lists_[name];
  if (!slot) {
    slot = std::make_unique<std::ofstream>(temp_ / (name + ".txt"));
    *slot << "# timestamp filename (written by mspipe sensors.record)\n";
    fs::create_directories(temp_ / name);
  }
  return *slot;
}

void FrameRecorder::add(const Frame& frame) {
  char stem[32];
  std::snprintf(stem, sizeof stem, "%06zu", count_);
  char stamp[32];
  std::snprintf(stamp, sizeof stamp, "%.9f", frame.timestamp);
  auto write = [&](const std::string& kind, const cv::Mat& image, const std::string& ext) {
    if (image.empty()) return;
    const std::string rel = kind + "/" + stem + ext;
    std::ofstream& entries = list(kind);  // creates the folder on first use
    if (!cv::imwrite((temp_ / rel).string(), image)) throw Error("cannot write " + (temp_ / rel).string());
    entries << stamp << ' ' << rel << '\n';
  };
  const std::string name = frame.source.empty() ? "(frame " + std::to_string(frame.index) + ")" : frame.source;
  if (frame.image.empty()) throw DataError(name, "frame has no image");
  auto describe = [](const cv::Mat& m) {
    return std::to_string(m.cols) + "x" + std::to_string(m.rows) + " with " + std::to_string(m.channels()) +
           " channel(s) of depth " + std::to_string(m.depth());
  };
  // One recording, one image size and type: its metadata (and every reader) takes the first frame's.
  if (count_ > 0 && (frame.image.size() != first_size_ || frame.image.type() != first_type_)) {
    cv::Mat first(first_size_, first_type_);
    throw DataError(name, "the image is " + describe(frame.image) + " but the recording's first frame was " +
                              describe(first) + ": a recording holds frames of one size and type");
  }
  for (const auto& [what, m] : {std::pair<const char*, const cv::Mat*>{"depth", &frame.depth},
                                {"right image", &frame.right},
                                {"labels", &frame.labels},
                                {"mask", &frame.mask}}) {
    if (!m->empty() && m->size() != frame.image.size())
      throw DataError(
          name, std::string("its ") + what + " is " + describe(*m) + " but the image is " + describe(frame.image));
  }
  // Lossless containers only: PNG for 8- and 16-bit images, TIFF for one float
  // channel, PFM for three (OpenCV 4.6's multi-channel float TIFF is lossy).
  auto ext_for = [&](const cv::Mat& m) -> std::string {
    if (m.depth() == CV_8U || m.depth() == CV_16U) return ".png";
    if (m.type() == CV_32FC1) return ".tiff";
    if (m.type() == CV_32FC3) return ".pfm";
    throw DataError(name, "cannot record an image of OpenCV type " + std::to_string(m.type()) + " without loss");
  };
  write("rgb", frame.image, ext_for(frame.image));
  if (!frame.depth.empty()) {
    if (options_.float_depth) {
      write("depth", frame.depth, ".tiff");
    } else {
      cv::Mat d16;
      frame.depth.convertTo(d16, CV_16U, options_.depth_scale);
      write("depth", d16, ".png");
    }
  }
  write("right", frame.right, ext_for(frame.right));
  write("labels", frame.labels, ext_for(frame.labels));
  write("mask", frame.mask, ext_for(frame.mask));
  if (count_ == 0) {
    first_size_ = frame.image.size();
    first_type_ = frame.image.type();
    meta_.camera = frame.camera;
    if (!frame.right.empty()) {
      meta_.camera_right = frame.camera_right;
      meta_.T_left_right = frame.T_left_right;
    }
  }
  ++count_;
}

void FrameRecorder::add_pose(const CameraPose& pose) {
  if (pose.valid) poses_.poses.push_back({pose.timestamp, pose.T_world_camera});
}

void FrameRecorder::finish() {
  for (auto& [name, stream] : lists_) {
    stream->flush();
    if (!*stream) throw Error("cannot write " + (temp_ / (name + ".txt")).string());
    stream->close();
  }
  if (!poses_.poses.empty()) write_tum_trajectory(temp_ / "groundtruth.txt", poses_);
  meta_.frames = count_;
  write_recording_metadata(temp_ / "metadata.yaml", meta_);
  std::error_code ec;
  if (fs::exists(final_)) {
    // Replace only an older recording, never a folder of something else.
    if (!fs::exists(final_ / "metadata.yaml") && !fs::is_empty(final_))
      throw Error("will not replace " + final_.string() + ": it exists and is not an mspipe recording");
    fs::remove_all(final_, ec);
  }
  fs::rename(temp_, final_, ec);
  if (ec) throw Error("cannot move the recording into " + final_.string() + ": " + ec.message());
  finished_ = true;
}

}  // namespace mspipe::sensors
