// How a labelled dataset's mask values map to mspipe's labels, so that masks
// drawn by other people (Endoscapes2023, CholecSeg8k, a user's own set) can be
// read as mspipe label images and scored. A mapping file has one `value name`
// per line: a mask value 0-255 and a mspipe label name (core's
// surgical_labels()) or `ignore` (pixels no score counts); `#` starts a
// comment. The shipped files are models/datasets/*.txt; the training script
// (tools/train_real_segmentation.py) reads the same files.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

namespace mspipe::segmentation {

/// The label value written for ignored pixels (mspipe's ids are all below it).
constexpr std::uint8_t kIgnoreLabel = 255;

struct DatasetLabelMap {
  std::string file;  ///< where it was read from, for messages
  /// Per mask value: the mspipe label id, kIgnoreLabel, or -1 when the file
  /// does not list the value (a mask holding it is an error).
  std::array<int, 256> id{};
};

/// Reads a mapping file. Throws DataError naming the file and line of a
/// malformed line, a value outside 0-255, a value listed twice, or a name that
/// is neither a mspipe label ("did you mean") nor `ignore`.
DatasetLabelMap read_dataset_label_map(const std::filesystem::path& file);

/// The mspipe label image (CV_8UC1, kIgnoreLabel where ignored) of a dataset's
/// mask: CV_8UC1, or a colour mask whose channels are equal (CholecSeg8k's
/// watershed masks; the first channel is read). Throws DataError naming
/// `source` and the first value the mapping does not list.
cv::Mat map_dataset_labels(const cv::Mat& mask, const DatasetLabelMap& map, const std::string& source);

}  // namespace mspipe::segmentation
