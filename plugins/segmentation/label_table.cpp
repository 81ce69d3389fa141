#include "label_table.hpp"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "mspipe/error.hpp"
#include "mspipe/payloads/surgical_labels.hpp"
#include "mspipe/runtime/diagnostics.hpp"

namespace mspipe::segmentation {

namespace {

// The table and the line each label stands on.
std::vector<LabelInfo> parse_label_table(const std::filesystem::path& file, std::vector<int>& lines) {
  std::ifstream in(file);
  if (!in) throw DataError(file.string(), "cannot open the label table");
  std::vector<LabelInfo> table;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream fields(line);
    std::string first;
    if (!(fields >> first)) continue;
    std::istringstream id_text(first);
    int id = 0;
    if (!(id_text >> id) || !id_text.eof())
      throw DataError(file.string(), number, "expected 'id name red green blue', the id '" + first + "' is no integer");
    LabelInfo label;
    label.id = id;
    int rgb[3] = {0, 0, 0};
    if (!(fields >> label.name >> rgb[0] >> rgb[1] >> rgb[2]))
      throw DataError(file.string(), number, "expected 'id name red green blue'");
    std::string extra;
    if (fields >> extra) throw DataError(file.string(), number, "unexpected '" + extra + "' after the colour");
    for (int c : rgb) {
      if (c < 0 || c > 255)
        throw DataError(file.string(), number, "colour component " + std::to_string(c) + " outside [0, 255]");
    }
    if (id != static_cast<int>(table.size())) {
      throw DataError(
          file.string(), number,
          "ids must run 0..N-1 in order: expected " + std::to_string(table.size()) + ", got " + std::to_string(id));
    }
    for (const LabelInfo& other : table) {
      if (other.name == label.name) throw DataError(file.string(), number, "label name '" + label.name + "' repeats");
    }
    label.colour_bgr = cv::Vec3b(static_cast<std::uint8_t>(rgb[2]), static_cast<std::uint8_t>(rgb[1]),
                                 static_cast<std::uint8_t>(rgb[0]));
    table.push_back(label);
    lines.push_back(number);
  }
  if (table.empty()) throw DataError(file.string(), "the label table has no labels");
  if (table.size() > 256) throw DataError(file.string(), "more than 256 labels do not fit 8-bit label images");
  return table;
}

}  // namespace

std::vector<LabelInfo> read_label_table(const std::filesystem::path& file) {
  std::vector<int> lines;
  return parse_label_table(file, lines);
}

std::vector<LabelInfo> read_model_label_table(const std::filesystem::path& file) {
  std::vector<int> lines;
  std::vector<LabelInfo> table = parse_label_table(file, lines);
  const std::vector<std::string> known = surgical_label_names();
  for (std::size_t c = 0; c < table.size(); ++c) {
    const int id = surgical_label_id(table[c].name);
    if (id < 0) {
      throw DataError(file.string(), lines[c],
                      "'" + table[c].name + "' is not one of mspipe's labels" + did_you_mean(table[c].name, known) +
                          " (core/include/mspipe/payloads/surgical_labels.hpp lists them)");
    }
    table[c].id = id;
  }
  return table;
}

std::string format_label_table(const std::vector<LabelInfo>& table) {
  std::ostringstream out;
  out << "# id name red green blue\n";
  for (const LabelInfo& l : table) {
    out << l.id << ' ' << l.name << ' ' << int(l.colour_bgr[2]) << ' ' << int(l.colour_bgr[1]) << ' '
        << int(l.colour_bgr[0]) << '\n';
  }
  return out.str();
}

std::vector<int> label_ids(const std::vector<LabelInfo>& table, const std::vector<std::string>& names) {
  std::vector<int> ids;
  for (const std::string& name : names) {
    int found = -1;
    for (const LabelInfo& l : table) {
      if (l.name == name) found = l.id;
    }
    if (found < 0) {
      std::string known;
      for (const LabelInfo& l : table) known += (known.empty() ? "" : ", ") + l.name;
      throw std::invalid_argument("unknown label '" + name + "' (the table has: " + known + ")");
    }
    ids.push_back(found);
  }
  return ids;
}

cv::Mat colourise_labels(const cv::Mat& labels, const std::vector<LabelInfo>& table) {
  if (labels.type() != CV_8UC1) throw std::invalid_argument("colourise_labels needs a CV_8UC1 label image");
  cv::Vec3b lut[256];
  for (auto& c : lut) c = cv::Vec3b(255, 255, 255);
  for (const LabelInfo& l : table) {
    if (l.id >= 0 && l.id < 256) lut[l.id] = l.colour_bgr;
  }
  cv::Mat out(labels.size(), CV_8UC3);
  for (int y = 0; y < labels.rows; ++y) {
    const std::uint8_t* s = labels.ptr<std::uint8_t>(y);
    cv::Vec3b* o = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < labels.cols; ++x) o[x] = lut[s[x]];
  }
  return out;
}

cv::Mat overlay_labels(const cv::Mat& bgr, const cv::Mat& labels, const std::vector<LabelInfo>& table, double alpha) {
  if (bgr.type() != CV_8UC3 || bgr.size() != labels.size())
    throw std::invalid_argument("overlay_labels needs a CV_8UC3 image of the label image's size");
  const cv::Mat colours = colourise_labels(labels, table);
  cv::Mat out;
  cv::addWeighted(bgr, 1.0 - alpha, colours, alpha, 0.0, out);
  // Boundaries: pixels whose right or lower neighbour has another label.
  for (int y = 0; y + 1 < labels.rows; ++y) {
    const std::uint8_t* a = labels.ptr<std::uint8_t>(y);
    const std::uint8_t* b = labels.ptr<std::uint8_t>(y + 1);
    cv::Vec3b* o = out.ptr<cv::Vec3b>(y);
    const cv::Vec3b* c = colours.ptr<cv::Vec3b>(y);
    for (int x = 0; x + 1 < labels.cols; ++x) {
      if (a[x] != a[x + 1] || a[x] != b[x]) o[x] = c[x];
    }
  }
  return out;
}

cv::Mat labels_to_mask(const cv::Mat& labels, const std::vector<int>& ids, int dilate_px) {
  if (labels.type() != CV_8UC1 && labels.type() != CV_16UC1)
    throw std::invalid_argument("labels_to_mask needs a CV_8UC1 or CV_16UC1 label image");
  cv::Mat mask = cv::Mat::zeros(labels.size(), CV_8UC1);
  for (int id : ids) {
    cv::Mat hit;
    cv::compare(labels, cv::Scalar(id), hit, cv::CMP_EQ);
    mask |= hit;
  }
  if (dilate_px > 0) {
    const cv::Mat disc = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * dilate_px + 1, 2 * dilate_px + 1));
    cv::dilate(mask, mask, disc);
  }
  return mask;
}

}  // namespace mspipe::segmentation
