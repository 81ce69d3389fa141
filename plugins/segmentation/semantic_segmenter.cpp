#include "semantic_segmenter.hpp"

#include <fstream>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "mspipe/error.hpp"

namespace mspipe::segmentation {

std::string SemanticModelOptions::validate() const {
  if (input_width < 8 || input_width > 4096)
    return "input_width = " + std::to_string(input_width) + " must lie in [8, 4096]";
  if (input_height < 8 || input_height > 4096)
    return "input_height = " + std::to_string(input_height) + " must lie in [8, 4096]";
  if (!(scale > 0)) return "scale = " + std::to_string(scale) + " must be > 0";
  return {};
}

namespace {

std::string first_line(const std::string& text) {
  std::string s = text.substr(0, text.find('\n'));
  return s.size() > 300 ? s.substr(0, 300) + "..." : s;
}

}  // namespace

SemanticSegmenter::SemanticSegmenter(const std::filesystem::path& model_file, std::vector<LabelInfo> table,
                                     const SemanticModelOptions& options)
    : file_(model_file), table_(std::move(table)), options_(options) {
  if (const auto problem = options_.validate(); !problem.empty()) throw std::invalid_argument(problem);
  if (table_.empty()) throw std::invalid_argument("the label table is empty");
  for (const LabelInfo& l : table_) {
    if (l.id < 0 || l.id > 255) throw std::invalid_argument("label id " + std::to_string(l.id) + " outside [0, 255]");
  }
  if (!std::ifstream(file_)) throw DataError(file_.string(), "cannot open the model file");
  try {
    net_ = cv::dnn::readNetFromONNX(file_.string());
  } catch (const cv::Exception& e) {
    throw DataError(file_.string(), "not an ONNX model that OpenCV's dnn can read (" + first_line(e.what()) + ")");
  }
  if (net_.empty()) throw DataError(file_.string(), "not an ONNX model that OpenCV's dnn can read (empty network)");
  net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  cv::Mat out;
  try {
    out = forward(cv::Mat::zeros(options_.input_height, options_.input_width, CV_8UC3));
  } catch (const cv::Exception& e) {
    throw DataError(file_.string(), "the model does not run on a " + std::to_string(options_.input_width) + "x" +
                                        std::to_string(options_.input_height) + " BGR input (" + first_line(e.what()) +
                                        ")");
  }
  if (out.dims != 4 || out.size[0] != 1) {
    throw DataError(file_.string(), "the model's output has " + std::to_string(out.dims) +
                                        " dimensions; expected 1 x labels x height x width");
  }
  if (out.size[1] != static_cast<int>(table_.size())) {
    throw DataError(file_.string(), "the model gives " + std::to_string(out.size[1]) +
                                        " scores per pixel but the label table has " + std::to_string(table_.size()) +
                                        " labels");
  }
  output_size_ = cv::Size(out.size[3], out.size[2]);
}

cv::Mat SemanticSegmenter::forward(const cv::Mat& bgr) {
  const cv::Mat blob =
      cv::dnn::blobFromImage(bgr, options_.scale, cv::Size(options_.input_width, options_.input_height),
                             cv::Scalar::all(options_.mean), options_.swap_rb, false, CV_32F);
  net_.setInput(blob);
  return net_.forward().clone();
}

cv::Mat SemanticSegmenter::segment(const cv::Mat& image) {
  if (image.empty()) throw std::invalid_argument("segment: empty image");
  cv::Mat bgr;
  if (image.type() == CV_8UC3) {
    bgr = image;
  } else if (image.type() == CV_8UC1) {
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  } else if (image.type() == CV_8UC4) {  // PNG with alpha: the colour is what the camera saw
    cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
  } else {
    throw std::invalid_argument("segment: expected an 8-bit BGR, BGRA or grey image, got OpenCV type " +
                                std::to_string(image.type()));
  }
  const cv::Mat scores = forward(bgr);  // 1 x C x h x w
  const int classes = scores.size[1], h = scores.size[2], w = scores.size[3];
  std::vector<cv::Mat> planes(static_cast<std::size_t>(classes));
  for (int c = 0; c < classes; ++c) {
    planes[static_cast<std::size_t>(c)] = cv::Mat(h, w, CV_32F, const_cast<float*>(scores.ptr<float>(0, c)));
  }
  const bool resize_scores = options_.upsample_scores && (w != image.cols || h != image.rows);
  if (resize_scores) {
    for (cv::Mat& p : planes) {
      cv::Mat r;
      cv::resize(p, r, image.size(), 0, 0, cv::INTER_LINEAR);
      p = r;
    }
  }
  const cv::Size size = planes.front().size();
  cv::Mat labels(size, CV_8UC1, cv::Scalar(0));
  cv::Mat best = planes.front().clone();
  for (int c = 1; c < classes; ++c) {
    const cv::Mat& p = planes[static_cast<std::size_t>(c)];
    for (int y = 0; y < size.height; ++y) {
      const float* s = p.ptr<float>(y);
      float* b = best.ptr<float>(y);
      std::uint8_t* l = labels.ptr<std::uint8_t>(y);
      for (int x = 0; x < size.width; ++x) {
        if (s[x] > b[x]) {
          b[x] = s[x];
          l[x] = static_cast<std::uint8_t>(c);  // the channel; mapped to the table's id below
        }
      }
    }
  }
  bool identity = true;
  cv::Mat lut(1, 256, CV_8UC1, cv::Scalar(0));
  for (int c = 0; c < classes; ++c) {
    lut.at<std::uint8_t>(c) = static_cast<std::uint8_t>(table_[static_cast<std::size_t>(c)].id);
    identity = identity && table_[static_cast<std::size_t>(c)].id == c;
  }
  if (!identity) cv::LUT(labels, lut, labels);
  if (labels.size() != image.size()) cv::resize(labels, labels, image.size(), 0, 0, cv::INTER_NEAREST);
  return labels;
}

}  // namespace mspipe::segmentation
