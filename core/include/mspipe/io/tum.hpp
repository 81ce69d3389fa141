// TUM trajectory files: one pose per line, `timestamp tx ty tz qx qy qz qw`
// (camera-to-world, quaternion w last); '#' starts a comment line.
#pragma once

#include <filesystem>
#include <string>

#include "mspipe/export.hpp"
#include "mspipe/payloads/pose.hpp"

namespace mspipe {

/// Reads a TUM trajectory, sorted by time. Throws DataError naming the file and
/// line for a missing file, a line without 8 numbers, a non-finite value or a
/// quaternion far from unit length (it is normalised otherwise).
MSPIPE_API Trajectory read_tum_trajectory(const std::filesystem::path& file);

/// Writes a TUM trajectory atomically (full double precision).
MSPIPE_API void write_tum_trajectory(const std::filesystem::path& file, const Trajectory& trajectory);

/// One TUM line for a pose (no newline).
MSPIPE_API std::string format_tum_line(const StampedPose& pose);

}  // namespace mspipe
