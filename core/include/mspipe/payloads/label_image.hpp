// Per-pixel class labels and the table that names and colours them (the
// thesis's Table 7.1 label set is one such table).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "mspipe/payload.hpp"

namespace mspipe {

struct LabelInfo {
  int id = 0;
  std::string name;
  cv::Vec3b colour_bgr;
};

struct LabelImage {
  double timestamp = 0.0;
  std::uint64_t frame_index = 0;
  cv::Mat labels;  ///< CV_8UC1 class ids
  std::vector<LabelInfo> table;

  const LabelInfo* find(const std::string& name) const {
    for (const auto& l : table)
      if (l.name == name) return &l;
    return nullptr;
  }
};

}  // namespace mspipe

MSPIPE_PAYLOAD(mspipe::LabelImage, "mspipe.LabelImage")
