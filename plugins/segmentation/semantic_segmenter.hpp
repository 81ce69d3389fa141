// Per-pixel semantic labels from an ONNX network run with OpenCV's dnn module.
// Any model works whose input is one BGR image (N=1, 3 channels, scaled and
// shifted as the options say) and whose output is one score per label of the
// label table per pixel (1 x labels x h x w); the label is the best score.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include "mspipe/payloads/label_image.hpp"

namespace mspipe::segmentation {

struct SemanticModelOptions {
  int input_width = 160;  ///< the network's input size, pixels (images are resized to it)
  int input_height = 120;
  double scale = 1.0 / 255.0;  ///< input = (pixel - mean) * scale
  double mean = 0.0;
  bool swap_rb = false;  ///< true for networks trained on RGB
  /// True: resize the scores to the image and take the best there (smooth
  /// boundaries); false: take the best at the network's size and resize the
  /// labels (faster, blocky).
  bool upsample_scores = true;

  std::string validate() const;
};

class SemanticSegmenter {
 public:
  /// Loads the model and checks it against the table with one forward pass.
  /// Element c of `table` describes output channel c; its id is the value
  /// written for pixels whose best score is channel c (read_model_label_table
  /// gives mspipe's ids).
  /// Throws DataError naming the file: not an ONNX model OpenCV can read, an
  /// output that is not 1 x C x h x w, or C different from the table's size.
  SemanticSegmenter(const std::filesystem::path& model_file, std::vector<LabelInfo> table,
                    const SemanticModelOptions& options);

  /// Labels (CV_8UC1, the table's ids) of a BGR, BGRA or grey image, at the image's size.
  cv::Mat segment(const cv::Mat& image);

  const std::vector<LabelInfo>& table() const { return table_; }
  /// The size of the network's output (its label map before resizing).
  cv::Size output_size() const { return output_size_; }

 private:
  cv::Mat forward(const cv::Mat& bgr);
  std::filesystem::path file_;
  std::vector<LabelInfo> table_;
  SemanticModelOptions options_;
  cv::dnn::Net net_;
  cv::Size output_size_;
};

}  // namespace mspipe::segmentation
