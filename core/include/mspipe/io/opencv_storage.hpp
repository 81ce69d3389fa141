// Reading OpenCV FileStorage files (YAML, XML, JSON) that come from outside:
// calibrations, a recording's metadata.yaml, EuRoC's sensor.yaml.
#pragma once

#include <filesystem>

#include <opencv2/core/persistence.hpp>

#include "mspipe/export.hpp"

namespace mspipe {

/// Opens `file` for reading into `fs`. Throws DataError naming the file (and
/// the line, where there is one) when it cannot be read, instead of what
/// OpenCV throws. A YAML key that starts with ':' is refused before OpenCV
/// parses the file: its parser measures such a key backwards from the ':',
/// reads before the key and throws std::length_error (found by fuzzing).
MSPIPE_API void open_file_storage(cv::FileStorage& fs, const std::filesystem::path& file);

/// Before `node >> mat` for a map node (an opencv-matrix): its rows and cols
/// must be non-negative integers and its data must hold rows x cols values.
/// OpenCV allocates rows x cols before it reads the data, and takes a rows or
/// cols that is not a number as 2147483647 (64 GB for 'rows: x', found by
/// fuzzing). Throws DataError naming the file and `key`; other nodes pass.
MSPIPE_API void check_matrix_node(const cv::FileNode& node, const std::filesystem::path& file, const std::string& key);

}  // namespace mspipe
