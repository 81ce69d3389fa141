#include "signal.hpp"

#include <cmath>

namespace mspipe::util {

SignalGenerator::SignalGenerator(const SignalOptions& options) : options_(options), rng_(options.seed) {}

double SignalGenerator::next(std::uint64_t index) {
  const double t = timestamp(index);
  double v = options_.kind == "ramp" ? static_cast<double>(index)
                                     : options_.amplitude * std::sin(2.0 * M_PI * options_.frequency_hz * t);
  v += options_.offset;
  if (options_.noise_std > 0) v += options_.noise_std * noise_(rng_);
  return v;
}

}  // namespace mspipe::util
