// Map files: a SLAM map saved so that a later run can localise in it
// (load, relocalise the first frame, track).
//
// A compact, versioned, little-endian binary file (".msmap"): the camera
// model and sensor mode, the pyramid constants, a fingerprint of the
// vocabulary, then every live keyframe (pose, keypoints, descriptors,
// per-feature depth / right-image u and class label, spanning-tree parent,
// loop edges, kinematics), every live map point (position, descriptor, normal and
// scale range, colour, observations, breathing motion), the map's motion
// field, and a 64-bit FNV-1a checksum. Motions are sinusoids of absolute time:
// the keyframes' clock, which a later run shares only when it replays the
// same recording (another run's breathing phase needs the model fitted again). Bag-of-words
// vectors are recomputed from the vocabulary at load, the covisibility graph
// from the observations; the database, the origins and the id counters are
// restored. Written atomically (temporary file, then rename).
//
//   save_map("run1/map.msmap", slam.map(), SensorMode::kStereo, vocabulary);
//   ...
//   const LoadedMap loaded = load_map("run1/map.msmap", map, vocabulary, expect);
//
// Errors are mspipe::DataError naming the file: missing or unreadable, not a
// map file, another format version, truncated, corrupt (checksum), or saved
// with another camera, sensor mode, pyramid or vocabulary than the run's.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "features/bow_vocabulary.hpp"
#include "mspipe/payloads/camera_model.hpp"
#include "tracking/map.hpp"
#include "tracking/slam_frame.hpp"
#include "tracking/tracking.hpp"

namespace mspipe::slam {

/// The version written. Version 2 added the keyframes' per-feature class labels
/// (so a loaded map keeps its semantic labels); version 3 the breathing model
/// (each point's periodic motion and the motion field new points take theirs
/// from), so a loaded map's tissue keeps breathing; version 4 each keyframe's
/// map of the Atlas (several maps not yet merged, each in its own world).
/// Older files still load, without what they lack (one map).
inline constexpr std::uint32_t kMapFileVersion = 4;
inline constexpr std::uint32_t kOldestMapFileVersion = 1;

/// What a map file says about itself (read_map_header reads only this).
struct MapFileHeader {
  std::uint32_t version = 0;
  SensorMode mode = SensorMode::kMonocular;
  CameraModel camera;
  double baseline_m = 0.0;  ///< stereo / RGB-D virtual baseline; 0 monocular
  double th_depth_m = 0.0;  ///< "close" depth bound
  int pyramid_levels = 0;
  double pyramid_factor = 0.0;
  std::uint64_t vocabulary_fingerprint = 0;
  std::uint64_t vocabulary_words = 0;
  std::uint64_t keyframes = 0, points = 0;
  std::uint64_t bytes = 0;  ///< file size
};

/// A hash of the vocabulary's shape and weights: two vocabularies with the
/// same fingerprint turn descriptors into the same words.
std::uint64_t vocabulary_fingerprint(const BowVocabulary& vocabulary);

/// Saves the live keyframes and points of `map` (locks Map::mutex(); stop or
/// drain local mapping and loop closing first for a consistent file), in
/// format `version` (an older one for an older build's reader). Throws
/// std::invalid_argument for an empty map, keyframes with different cameras,
/// a version outside [kOldestMapFileVersion, kMapFileVersion], or content the
/// version cannot hold (labels before 2, breathing motions before 3: never
/// dropped silently); mspipe::Error when the file cannot be written. Returns
/// the header written.
MapFileHeader save_map(const std::string& path, const Map& map, SensorMode mode, const BowVocabulary& vocabulary,
                       std::uint32_t version = kMapFileVersion);

/// Reads and checks the header only (magic, version, size).
MapFileHeader read_map_header(const std::string& path);

/// What the loading run requires of the file; unset fields are not checked.
struct MapLoadExpectations {
  std::optional<SensorMode> mode;
  std::optional<CameraModel> camera;  ///< size, intrinsics and distortion must match
  std::optional<double> baseline_m;   ///< stereo / RGB-D baseline (1e-6 relative)
  std::optional<int> pyramid_levels;
  std::optional<double> pyramid_factor;
};

struct LoadedMap {
  MapFileHeader header;
  std::shared_ptr<const SlamCamera> camera;     ///< shared by the loaded keyframes
  std::shared_ptr<const ScalePyramid> pyramid;  ///< shared by the loaded keyframes
  std::uint64_t breathing_points = 0;           ///< points with a saved breathing motion
  double load_ms = 0.0;
};

/// Fills `map`, which must be empty (std::invalid_argument otherwise), with
/// the file's content (locks Map::mutex()). The vocabulary must be the one
/// the map was saved with. On error `map` is left empty.
LoadedMap load_map(const std::string& path, Map& map, const BowVocabulary& vocabulary,
                   const MapLoadExpectations& expect = {});

}  // namespace mspipe::slam
