#include "dynamic/semantic_filter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace mspipe::slam {

std::string SemanticOptions::validate() const {
  for (int c : classes)
    if (c < 0 || c > 65535) return "classes contains " + std::to_string(c) + ", outside [0, 65535]";
  if (dilation_px < 0 || dilation_px > 100)
    return "dilation_px = " + std::to_string(dilation_px) + " is outside [0, 100]";
  return {};
}

namespace {

template <class T>
void mark_classes(const cv::Mat& labels, const std::vector<int>& classes, cv::Mat& region) {
  // A lookup table over the label range: one branch-free test per pixel.
  const int range = std::is_same_v<T, std::uint8_t> ? 256 : 65536;
  std::vector<std::uint8_t> dynamic(static_cast<std::size_t>(range), 0);
  for (int c : classes)
    if (c < range) dynamic[static_cast<std::size_t>(c)] = 255;
  for (int r = 0; r < labels.rows; ++r) {
    const T* in = labels.ptr<T>(r);
    std::uint8_t* out = region.ptr<std::uint8_t>(r);
    for (int c = 0; c < labels.cols; ++c) out[c] |= dynamic[in[c]];
  }
}

}  // namespace

namespace {

// What semantic_region() and semantic_at() read from the frame, checked: the
// size the verdicts refer to, and whether labels and the mask take part.
struct SemanticSources {
  bool labels = false, mask = false;
  cv::Size size;
};

SemanticSources semantic_sources(const Frame& frame, const SemanticOptions& options) {
  SemanticSources s;
  s.labels = !frame.labels.empty() && !options.classes.empty();
  s.mask = options.use_mask && !frame.mask.empty();
  if (!s.labels && !s.mask) return s;
  s.size = frame.image.empty() ? (s.labels ? frame.labels.size() : frame.mask.size()) : frame.image.size();
  if (s.labels) {
    if (frame.labels.size() != s.size)
      throw std::invalid_argument("semantic filter: labels are " + std::to_string(frame.labels.cols) + "x" +
                                  std::to_string(frame.labels.rows) + ", the image " + std::to_string(s.size.width) +
                                  "x" + std::to_string(s.size.height));
    if (frame.labels.type() != CV_8UC1 && frame.labels.type() != CV_16UC1)
      throw std::invalid_argument("semantic filter: labels must be CV_8UC1 or CV_16UC1");
  }
  if (s.mask && (frame.mask.size() != s.size || frame.mask.type() != CV_8UC1))
    throw std::invalid_argument("semantic filter: the mask must be CV_8UC1 of the image's size");
  return s;
}

cv::Mat dilation_element(int radius) {
  const int d = 2 * radius + 1;
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(d, d));
}

}  // namespace

cv::Mat semantic_region(const Frame& frame, const SemanticOptions& options) {
  const SemanticSources src = semantic_sources(frame, options);
  if (!src.labels && !src.mask) return {};
  cv::Mat region(src.size, CV_8UC1, cv::Scalar(0));
  if (src.labels) {
    if (frame.labels.type() == CV_8UC1)
      mark_classes<std::uint8_t>(frame.labels, options.classes, region);
    else
      mark_classes<std::uint16_t>(frame.labels, options.classes, region);
  }
  if (src.mask) region.setTo(255, frame.mask);
  if (options.dilation_px > 0) cv::dilate(region, region, dilation_element(options.dilation_px));
  return region;
}

std::vector<std::uint8_t> semantic_at(const Frame& frame, const SemanticOptions& options,
                                      const std::vector<cv::KeyPoint>& keypoints) {
  const SemanticSources src = semantic_sources(frame, options);
  if (!src.labels && !src.mask) return {};
  std::vector<std::uint8_t> dynamic_class;
  if (src.labels) {
    dynamic_class.assign(frame.labels.type() == CV_8UC1 ? 256 : 65536, 0);
    for (int c : options.classes)
      if (c < static_cast<int>(dynamic_class.size())) dynamic_class[static_cast<std::size_t>(c)] = 1;
  }
  auto dynamic_pixel = [&](int x, int y) {
    if (src.mask && frame.mask.at<std::uint8_t>(y, x) != 0) return true;
    if (!src.labels) return false;
    const int label =
        frame.labels.type() == CV_8UC1 ? frame.labels.at<std::uint8_t>(y, x) : frame.labels.at<std::uint16_t>(y, x);
    return dynamic_class[static_cast<std::size_t>(label)] != 0;
  };
  // The dilated region at p is set when some pixel p - b, b in the (symmetric)
  // element, is: the same offsets cv::dilate uses, so both paths agree.
  std::vector<cv::Point> offsets{{0, 0}};
  if (options.dilation_px > 0) {
    offsets.clear();
    const cv::Mat e = dilation_element(options.dilation_px);
    for (int r = 0; r < e.rows; ++r)
      for (int c = 0; c < e.cols; ++c)
        if (e.at<std::uint8_t>(r, c)) offsets.emplace_back(c - options.dilation_px, r - options.dilation_px);
  }
  std::vector<std::uint8_t> out(keypoints.size(), 0);
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    const int x = static_cast<int>(std::lround(keypoints[i].pt.x));
    const int y = static_cast<int>(std::lround(keypoints[i].pt.y));
    if (x < 0 || y < 0 || x >= src.size.width || y >= src.size.height) continue;
    for (const cv::Point& o : offsets) {
      const int u = x + o.x, v = y + o.y;
      if (u < 0 || v < 0 || u >= src.size.width || v >= src.size.height) continue;
      if (dynamic_pixel(u, v)) {
        out[i] = 1;
        break;
      }
    }
  }
  return out;
}

SemanticFilter::SemanticFilter(const SemanticOptions& options) : options_(options) {
  if (std::string e = options_.validate(); !e.empty()) throw std::invalid_argument("semantic filter: " + e);
}

namespace {
SemanticOptions options_from(const Params& p) {
  SemanticOptions o;
  o.classes.clear();
  for (std::int64_t c : p.integers("classes")) o.classes.push_back(static_cast<int>(c));
  o.use_mask = p.flag("use_mask");
  o.dilation_px = static_cast<int>(p.integer("dilation_px"));
  return o;
}
}  // namespace

SemanticFilter::SemanticFilter(const Params& params) : SemanticFilter(options_from(params)) {}

FeatureFilterInfo SemanticFilter::info() {
  const SemanticOptions d;
  FeatureFilterInfo info;
  info.name = "semantic";
  info.summary = "features on pixels of chosen classes (Frame labels) or on the Frame mask (thesis 7.3.3)";
  info.params = {
      ParamSpec::integers("classes", std::vector<std::int64_t>(d.classes.begin(), d.classes.end()))
          .range(0, 65535)
          .help("label ids whose pixels are dynamic (Table 7.1: 1 instrument, 2 SARAS instrument, 9 bladder, ...)"),
      ParamSpec::flag("use_mask", d.use_mask).help("also the frame's mask (nonzero pixels are dynamic)"),
      ParamSpec::integer("dilation_px", d.dilation_px).range(0, 100).unit("px").help("grow the region by this radius"),
  };
  info.make = [](const Params& p) -> std::unique_ptr<FeatureFilter> { return std::make_unique<SemanticFilter>(p); };
  info.evidence = FeatureEvidence::kSemantic;
  info.reads_previous = false;
  return info;
}

void SemanticFilter::evaluate(const FeatureFilterInput& input, FeatureFilterVerdict& verdict) {
  const std::size_t n = input.keypoints.size();
  verdict.reset(n);
  if (input.frame == nullptr) return;
  if (!verdict.want_objects) {
    // No objects wanted: look at the keypoints' pixels alone, not the whole image.
    const std::vector<std::uint8_t> dynamic = semantic_at(*input.frame, options_, input.keypoints);
    if (dynamic.empty()) return;
    verdict.dynamic = dynamic;
    verdict.tested.assign(n, 1);
    return;
  }
  region_ = semantic_region(*input.frame, options_);
  if (region_.empty()) return;
  verdict.num_objects = cv::connectedComponents(region_, components_, 8, CV_32S) - 1;  // label 0: background
  verdict.object.assign(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const int x = static_cast<int>(std::lround(input.keypoints[i].pt.x));
    const int y = static_cast<int>(std::lround(input.keypoints[i].pt.y));
    verdict.tested[i] = 1;
    if (x < 0 || y < 0 || x >= region_.cols || y >= region_.rows) continue;
    if (region_.at<std::uint8_t>(y, x) == 0) continue;
    verdict.dynamic[i] = 1;
    verdict.object[i] = components_.at<int>(y, x) - 1;
  }
}

}  // namespace mspipe::slam
