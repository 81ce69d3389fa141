// Files the camera calibration stages read: image lists from a folder or a
// glob, whitespace-separated matrices (the laparoscope session's *.txt), and
// the view number in a file name ("calib.left.images.7.png" -> 7).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace mspipe::calibration {

/// A folder (every image file in it) or a path whose file name has * and ?;
/// sorted by view number when every name has one, else by name. Throws
/// DataError when the folder is missing or nothing matches.
std::vector<std::filesystem::path> list_files(const std::filesystem::path& folder_or_glob);

/// The last run of digits in the file name, or nothing.
std::optional<long> view_number(const std::filesystem::path& file);

/// A rows x cols matrix of whitespace-separated numbers. Throws DataError naming the file.
Eigen::MatrixXd read_text_matrix(const std::filesystem::path& file, int rows, int cols);

}  // namespace mspipe::calibration
