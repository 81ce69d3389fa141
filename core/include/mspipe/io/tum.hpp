// TUM trajectory files: one pose per line, `timestamp tx ty tz qx qy qz qw`
// (camera-to-world, quaternion w last); '#' starts a comment line.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "mspipe/export.hpp"
#include "mspipe/payloads/pose.hpp"

namespace mspipe {

/// Reads a TUM trajectory, sorted by time. Throws DataError naming the file and
/// line for a missing file, a line without 8 numbers, a non-finite value or a
/// quaternion far from unit length (it is normalised otherwise).
MSPIPE_API Trajectory read_tum_trajectory(const std::filesystem::path& file);

/// One frame of a trajectory file: its pose, or none (a frame without a pose
/// is written as a comment, "# TIMESTAMP lost", which readers skip).
struct TumRow {
  double timestamp = 0.0;
  std::optional<Eigen::Isometry3d> T_world_camera;
};

struct TumWriteOptions {
  /// The first line (a comment), without the newline.
  std::string header = "# timestamp tx ty tz qx qy qz qw (camera-to-world)";
  /// Decimals of the pose values: -1 writes full double precision (%.17g);
  /// else that many, fixed. The timestamp always has 9 (nanoseconds).
  int pose_decimals = -1;
};

/// Writes TUM rows atomically (AtomicFile: whole or not at all).
MSPIPE_API void write_tum_rows(const std::filesystem::path& file, const std::vector<TumRow>& rows,
                               const TumWriteOptions& options = {});

/// Writes a TUM trajectory atomically (full double precision).
MSPIPE_API void write_tum_trajectory(const std::filesystem::path& file, const Trajectory& trajectory);

/// One TUM line for a pose (no newline); pose_decimals as in TumWriteOptions.
MSPIPE_API std::string format_tum_line(const StampedPose& pose, int pose_decimals = -1);

}  // namespace mspipe
