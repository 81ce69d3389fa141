#include "dataset_labels.hpp"

#include <fstream>
#include <sstream>

#include "mspipe/error.hpp"
#include "mspipe/payloads/surgical_labels.hpp"
#include "mspipe/runtime/diagnostics.hpp"

namespace mspipe::segmentation {

DatasetLabelMap read_dataset_label_map(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw DataError(file.string(), "cannot open the dataset label mapping");
  DatasetLabelMap map;
  map.file = file.string();
  map.id.fill(-1);
  std::array<int, 256> line_of{};
  std::vector<std::string> names = surgical_label_names();
  names.push_back("ignore");
  std::string line;
  int number = 0, entries = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream fields(line);
    std::string value_text, name, extra;
    if (!(fields >> value_text)) continue;
    if (!(fields >> name) || (fields >> extra))
      throw DataError(map.file, number, "expected 'value name', got '" + line + "'");
    std::size_t used = 0;
    int value = -1;
    try {
      value = std::stoi(value_text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != value_text.size() || value < 0 || value > 255)
      throw DataError(map.file, number, "the mask value '" + value_text + "' is not an integer in [0, 255]");
    if (line_of[static_cast<std::size_t>(value)] != 0) {
      throw DataError(map.file, number,
                      "value " + value_text + " is mapped already on line " +
                          std::to_string(line_of[static_cast<std::size_t>(value)]));
    }
    int id = kIgnoreLabel;
    if (name != "ignore") {
      id = surgical_label_id(name);
      if (id < 0)
        throw DataError(map.file, number,
                        "'" + name + "' is neither a mspipe label nor 'ignore'" + did_you_mean(name, names));
    }
    map.id[static_cast<std::size_t>(value)] = id;
    line_of[static_cast<std::size_t>(value)] = number;
    ++entries;
  }
  if (entries == 0) throw DataError(map.file, "the dataset label mapping maps no value");
  return map;
}

cv::Mat map_dataset_labels(const cv::Mat& mask, const DatasetLabelMap& map, const std::string& source) {
  if (mask.empty()) throw DataError(source, "empty mask");
  if (mask.depth() != CV_8U) throw DataError(source, "the mask is not an 8-bit image");
  cv::Mat raw = mask;
  if (mask.channels() > 1) {
    std::vector<cv::Mat> planes;
    cv::split(mask, planes);
    for (std::size_t c = 1; c < planes.size() && c < 3; ++c) {
      if (cv::countNonZero(planes[c] != planes[0]) > 0)
        throw DataError(source, "a colour mask whose channels differ: expected one value per pixel");
    }
    raw = planes[0];
  }
  cv::Mat out(raw.size(), CV_8UC1);
  for (int y = 0; y < raw.rows; ++y) {
    const std::uint8_t* r = raw.ptr<std::uint8_t>(y);
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < raw.cols; ++x) {
      const int id = map.id[r[x]];
      if (id < 0) {
        throw DataError(source, "mask value " + std::to_string(r[x]) + " at pixel (" + std::to_string(x) + ", " +
                                    std::to_string(y) + ") is not in " + map.file);
      }
      o[x] = static_cast<std::uint8_t>(id);
    }
  }
  return out;
}

}  // namespace mspipe::segmentation
