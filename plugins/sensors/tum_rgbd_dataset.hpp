// TUM RGB-D folders: rgb.txt and depth.txt ("timestamp filename" per line, '#'
// comments), 16-bit depth PNGs with a depth scale (5000 per metre by default),
// optional groundtruth.txt (TUM trajectory). RGB and depth are associated by
// nearest timestamp within a tolerance (TUM's associate.py: best pairs first,
// each image used once).
//
// The same layout is what sensors.record writes, with optional right.txt,
// labels.txt and mask.txt lists, 32-bit float TIFF depth (metres) and a
// metadata.yaml holding the camera models, so a recording replays exactly.
#pragma once

#include <filesystem>
#include <optional>
#include <vector>

#include "frame_sequence.hpp"

namespace mspipe::sensors {

struct TimedFile {
  double timestamp = 0;
  std::filesystem::path file;
  int line = 0;  ///< its line in the list, for messages
};

/// Reads a TUM list file; throws DataError with file and line on malformed lines.
std::vector<TimedFile> read_timed_list(const std::filesystem::path& list);

/// Pairs (index into a, index into b) with |t_a - t_b| <= max_difference, best
/// pairs first, each element used once; sorted by a's time.
std::vector<std::pair<std::size_t, std::size_t>> associate_by_time(const std::vector<double>& a,
                                                                   const std::vector<double>& b, double max_difference);

/// Whether the folder must hold depth.txt.
enum class TumDepth {
  kAuto,      ///< required for a TUM RGB-D dataset; optional for a mspipe recording (metadata.yaml), which may be mono
  kRequired,  ///< a folder without depth.txt is a data error
  kNone,      ///< depth.txt is ignored: the colour images alone
};

struct TumRgbdOptions {
  TumDepth depth = TumDepth::kAuto;
  double depth_scale = 5000.0;        ///< 16-bit depth units per metre
  double max_difference = 0.02;       ///< association tolerance, seconds
  std::optional<CameraModel> camera;  ///< intrinsics; else metadata.yaml, else TUM's defaults
};

class TumRgbdSequence : public FrameSequence {
 public:
  TumRgbdSequence(const std::filesystem::path& folder, const TumRgbdOptions& options);

  std::size_t size() const override { return rgb_.size(); }
  std::optional<Frame> read(std::size_t index) override;
  std::optional<Trajectory> groundtruth() const override { return groundtruth_; }
  const CameraModel& camera() const { return camera_; }
  /// True when the intrinsics are TUM's defaults (nothing given, no metadata).
  bool default_intrinsics() const { return default_intrinsics_; }

 private:
  std::filesystem::path folder_;
  TumRgbdOptions options_;
  std::vector<TimedFile> rgb_;
  // Per rgb entry, the associated file of each optional list (empty path: none).
  std::vector<std::filesystem::path> depth_, right_, labels_, mask_;
  CameraModel camera_, camera_right_;
  Eigen::Isometry3d T_left_right_ = Eigen::Isometry3d::Identity();
  std::optional<Trajectory> groundtruth_;
  bool default_intrinsics_ = false;
};

}  // namespace mspipe::sensors
