// EuRoC / ASL dataset folders: mav0/cam0 (and cam1) with data.csv
// ("#timestamp [ns],filename"), data/ images and sensor.yaml (intrinsics
// fu fv cu cv, radial-tangential distortion, resolution, T_BS camera-to-body);
// ground truth in state_groundtruth_estimate0/ (body frame: data.csv as
// shipped, or groundtruth_tum.txt), converted to the camera frame with T_BS.
#pragma once

#include <filesystem>
#include <vector>

#include "frame_sequence.hpp"

namespace mspipe::sensors {

struct EurocCamera {
  std::string name;  ///< "cam0"
  CameraModel model;
  Eigen::Isometry3d T_body_camera = Eigen::Isometry3d::Identity();  ///< T_BS
  double rate_hz = 0;
  std::vector<std::int64_t> timestamps_ns;
  std::vector<std::filesystem::path> images;
};

/// Reads sensor.yaml and data.csv of one camera folder (throws DataError with file and line).
EurocCamera read_euroc_camera(const std::filesystem::path& camera_folder);

class EurocSequence : public FrameSequence {
 public:
  /// `root`: the sequence folder (holding mav0/) or mav0 itself; one camera
  /// (mono) or two (stereo: the first is the left).
  EurocSequence(const std::filesystem::path& root, const std::vector<std::string>& cameras);

  std::size_t size() const override { return cameras_[0].timestamps_ns.size(); }
  std::optional<Frame> read(std::size_t index) override;
  std::optional<Trajectory> groundtruth() const override { return groundtruth_; }

  const std::vector<EurocCamera>& cameras() const { return cameras_; }

 private:
  std::filesystem::path mav0_;
  std::vector<EurocCamera> cameras_;
  std::optional<Trajectory> groundtruth_;
};

}  // namespace mspipe::sensors
