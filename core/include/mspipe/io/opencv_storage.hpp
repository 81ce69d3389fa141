// Reading OpenCV FileStorage files (YAML, JSON, XML) that come from outside:
// calibrations, a recording's metadata.yaml, EuRoC's sensor.yaml.
#pragma once

#include <filesystem>

#include <opencv2/core/persistence.hpp>

#include "mspipe/export.hpp"

namespace mspipe {

/// Opens `file` for reading into `fs`. YAML (OpenCV's "%YAML:1.0" files
/// included) and JSON are parsed by yaml-cpp and handed to OpenCV as canonical
/// JSON: OpenCV 4.6's YAML parser crashes on some bad files (SIGSEGV, a
/// negative key length; found by fuzzing). XML goes to OpenCV as it is.
/// Throws DataError naming the file, and the line where there is one, for a
/// file that is not valid YAML, a key that is empty, repeated or not a name
/// (letters, digits, '_', '-', '.', spaces: what OpenCV's writer allows, and
/// the dots of settings files such as ORB-SLAM's 'Camera.fx'), a
/// non-finite number, a control character in a text, nesting beyond 64
/// levels, or a top level that is not keys and values. A key without a value
/// is left out, as OpenCV reads it.
MSPIPE_API void open_file_storage(cv::FileStorage& fs, const std::filesystem::path& file);

/// Before `node >> mat` for a map node (an opencv-matrix): its rows and cols
/// must be non-negative integers and its data must hold rows x cols values.
/// OpenCV allocates rows x cols before it reads the data, and takes a rows or
/// cols that is not a number as 2147483647 (64 GB for 'rows: x', found by
/// fuzzing). Throws DataError naming the file and `key`; other nodes pass.
MSPIPE_API void check_matrix_node(const cv::FileNode& node, const std::filesystem::path& file, const std::string& key);

}  // namespace mspipe
