// Writing what the SLAM made: the map as a binary little-endian PLY with
// positions, normals (the points' mean viewing directions, pointing away from
// the cameras) and the colour each point had where it was first observed;
// the per-frame records as CSV.
#pragma once

#include <string>
#include <vector>

#include "slam_system.hpp"

namespace mspipe::slam {

/// Writes `points` to `path` (through a temporary file, renamed when
/// complete). Throws std::runtime_error naming the file on failure.
void write_map_ply(const std::string& path, const std::vector<ExportedPoint>& points);

/// The semantic map (thesis Fig. 7.8): the labelled points (label >= 0) with
/// their label as a `label` (ushort) property, coloured by the Table 7.1
/// colours (mspipe/payloads/surgical_labels.hpp; ids beyond it grey). Through
/// a temporary file; returns the number of points written. Throws
/// std::runtime_error naming the file on failure.
std::size_t write_semantic_map_ply(const std::string& path, const std::vector<ExportedPoint>& points);

/// Writes one CSV row per frame (frame, timestamp, state, features, matches,
/// inliers, keyframe, rejected_mask, rejected_<filter> for each of
/// `filter_names`, time_ms, filter_ms) through a temporary file.
void write_tracking_csv(const std::string& path, const std::vector<FrameResult>& frames,
                        const std::vector<std::string>& filter_names);

/// Reads back what write_map_ply wrote (positions, normals, colours; for
/// tests and tools). Throws std::runtime_error naming the file and the problem.
std::vector<ExportedPoint> read_map_ply(const std::string& path);

}  // namespace mspipe::slam
