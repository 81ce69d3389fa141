// A set of named measurements on a stream (per-frame evaluation results).
#pragma once

#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "mspipe/payload.hpp"

namespace mspipe {

struct Metrics {
  double timestamp = 0.0;
  std::vector<std::pair<std::string, std::variant<double, std::string>>> values;
};

}  // namespace mspipe

MSPIPE_PAYLOAD(mspipe::Metrics, "mspipe.Metrics")
