// Label tables: the ids, names and colours a semantic model's output channels
// stand for. A text file, one label per line, `id name red green blue`
// (0-255), ids 0..N-1 in order (the channel), `#` starts a comment. The
// thesis's Table 7.1 is models/surgical_labels.txt; the real-data network's
// table is models/endoscapes_unet_labels.txt.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "mspipe/payloads/label_image.hpp"

namespace mspipe::segmentation {

/// Reads a label table. Throws DataError naming the file and line.
std::vector<LabelInfo> read_label_table(const std::filesystem::path& file);

/// Reads a network's label table: element c names output channel c, and its
/// name must be one of mspipe's labels (core's surgical_labels()); the result
/// carries mspipe's id for each channel (Table 7.1's models keep their ids,
/// a cholecystectomy model's gallbladder becomes 18), with the file's colour.
/// So label images written from any model hold mspipe label ids. Throws
/// DataError naming the file and line of an unknown name ("did you mean").
std::vector<LabelInfo> read_model_label_table(const std::filesystem::path& file);

/// The table as the file format spells it.
std::string format_label_table(const std::vector<LabelInfo>& table);

/// The ids of the labels called `names`. Throws std::invalid_argument naming
/// an unknown name and the table's names.
std::vector<int> label_ids(const std::vector<LabelInfo>& table, const std::vector<std::string>& names);

/// A BGR image of the labels' colours (ids outside the table: white).
cv::Mat colourise_labels(const cv::Mat& labels, const std::vector<LabelInfo>& table);

/// The image with the label colours blended in (`alpha` of the colour), and
/// the label boundaries drawn in full colour.
cv::Mat overlay_labels(const cv::Mat& bgr, const cv::Mat& labels, const std::vector<LabelInfo>& table,
                       double alpha = 0.5);

/// A binary mask (CV_8UC1, 255 on the chosen ids), dilated by a disc of
/// `dilate_px` radius when it is positive.
cv::Mat labels_to_mask(const cv::Mat& labels, const std::vector<int>& ids, int dilate_px = 0);

}  // namespace mspipe::segmentation
