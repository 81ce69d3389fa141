// A single number on a stream: signals, counters, per-frame measurements.
#pragma once

#include "mspipe/payload.hpp"

namespace mspipe {

struct Scalar {
  double value = 0.0;
};

}  // namespace mspipe

MSPIPE_PAYLOAD(mspipe::Scalar, "mspipe.Scalar")
