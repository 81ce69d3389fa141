#include <gtest/gtest.h>

#include <cmath>

#include "running_statistics.hpp"
#include "signal.hpp"

using mspipe::util::RunningStatistics;
using mspipe::util::SignalGenerator;
using mspipe::util::SignalOptions;

TEST(Signal, SineAndRampAreTheirFormulas) {
  SignalOptions o;
  o.rate_hz = 20;
  o.amplitude = 3;
  o.frequency_hz = 0.25;
  o.offset = 1.5;
  SignalGenerator sine(o);
  for (std::uint64_t i : {0u, 1u, 7u, 40u, 333u}) {
    const double t = static_cast<double>(i) / 20.0;
    EXPECT_DOUBLE_EQ(sine.timestamp(i), t);
    EXPECT_NEAR(sine.next(i), 1.5 + 3 * std::sin(2 * M_PI * 0.25 * t), 1e-12) << i;
  }
  o.kind = "ramp";
  SignalGenerator ramp(o);
  for (std::uint64_t i : {0u, 5u, 99u}) EXPECT_DOUBLE_EQ(ramp.next(i), static_cast<double>(i) + 1.5);
}

TEST(Signal, NoiseHasItsDeviationAndRepeatsWithItsSeed) {
  SignalOptions o;
  o.amplitude = 0;
  o.noise_std = 0.5;
  o.seed = 7;
  SignalGenerator a(o), b(o);
  o.seed = 8;
  SignalGenerator c(o);
  RunningStatistics noise;
  int same_as_other_seed = 0;
  for (std::uint64_t i = 0; i < 20000; ++i) {
    const double x = a.next(i);
    EXPECT_EQ(x, b.next(i));  // the same seed, the same samples
    same_as_other_seed += x == c.next(i);
    noise.add(x);
  }
  EXPECT_EQ(same_as_other_seed, 0);
  // 20 000 samples: the mean's standard error is 0.0035, the deviation's about 0.0025.
  EXPECT_NEAR(noise.mean(), 0.0, 0.015);
  EXPECT_NEAR(std::sqrt(noise.variance()), 0.5, 0.01);
}
