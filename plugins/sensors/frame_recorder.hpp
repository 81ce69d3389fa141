// Writes a frame stream to a folder in the TUM RGB-D layout that
// sensors.tum_rgbd replays exactly: rgb/ (PNG, lossless) with rgb.txt, depth/
// (32-bit float TIFF in metres, or 16-bit PNG scaled) with depth.txt, and
// right/, labels/, mask/ when present, groundtruth.txt for poses, and
// metadata.yaml with the camera models. Everything goes into a hidden
// temporary folder renamed into place by finish(): a recording appears whole
// or not at all.
#pragma once

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/pose.hpp"
#include "recording_metadata.hpp"

namespace mspipe::sensors {

struct RecorderOptions {
  bool float_depth = true;                    ///< TIFF float metres (exact) instead of 16-bit PNG
  double depth_scale = 5000.0;                ///< for 16-bit PNG depth
  std::map<std::string, std::string> source;  ///< copied into metadata.yaml
};

class FrameRecorder {
 public:
  FrameRecorder(std::filesystem::path folder, RecorderOptions options);
  ~FrameRecorder();  ///< removes the temporary folder unless finish() ran
  FrameRecorder(const FrameRecorder&) = delete;
  FrameRecorder& operator=(const FrameRecorder&) = delete;

  void add(const Frame& frame);
  void add_pose(const CameraPose& pose);
  /// Writes the lists and metadata and moves the folder into place (replacing an older one).
  void finish();
  std::size_t frames() const { return count_; }

 private:
  std::ofstream& list(const std::string& name);
  std::filesystem::path final_, temp_;
  RecorderOptions options_;
  std::map<std::string, std::unique_ptr<std::ofstream>> lists_;
  Trajectory poses_;
  RecordingMetadata meta_;
  std::size_t count_ = 0;
  cv::Size first_size_;  ///< the first frame's image size and type: a recording holds one (its metadata says it)
  int first_type_ = -1;
  bool finished_ = false;
};

}  // namespace mspipe::sensors
