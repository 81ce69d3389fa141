// The util.signal source's waveform, a plain class testable without the framework.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace mspipe::util {

/// A synthetic 1-D signal: a ramp, or a sinusoid with Gaussian noise (a
/// breathing-like trace when frequency is 0.2-0.33 Hz).
struct SignalOptions {
  std::string kind = "sine";  ///< "ramp" or "sine"
  double rate_hz = 30.0;      ///< samples per second (timestamps are index / rate)
  double amplitude = 1.0;
  double frequency_hz = 0.25;
  double offset = 0.0;
  double noise_std = 0.0;
  std::uint64_t seed = 1;
};

class SignalGenerator {
 public:
  explicit SignalGenerator(const SignalOptions& options);
  /// Sample `index`: its timestamp in seconds and its value.
  double timestamp(std::uint64_t index) const { return static_cast<double>(index) / options_.rate_hz; }
  double next(std::uint64_t index);

 private:
  SignalOptions options_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
};

}  // namespace mspipe::util
