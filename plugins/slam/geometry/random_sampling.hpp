// Seeded sampling of minimal sets for the RANSAC loops of the geometry
// library. std::mt19937_64 is specified bit-exactly by the standard, and the
// index mapping below is ours (std::uniform_int_distribution is not
// specified), so a seed gives the same sets with every standard library.
#pragma once

#include <array>
#include <cstdint>
#include <random>

namespace mspipe::slam {

class MinimalSetSampler {
 public:
  explicit MinimalSetSampler(std::uint64_t seed) : rng_(seed) {}

  /// K distinct indices in [0, n); requires n >= K.
  template <std::size_t K>
  std::array<int, K> sample(int n) {
    std::array<int, K> set{};
    for (std::size_t k = 0; k < K; ++k) {
      int candidate = 0;
      bool duplicate = true;
      while (duplicate) {
        // Multiply-shift maps 32 random bits onto [0, n) with negligible bias.
        candidate = static_cast<int>(((rng_() >> 32) * static_cast<std::uint64_t>(n)) >> 32);
        duplicate = false;
        for (std::size_t j = 0; j < k; ++j) duplicate = duplicate || set[j] == candidate;
      }
      set[k] = candidate;
    }
    return set;
  }

 private:
  std::mt19937_64 rng_;
};

}  // namespace mspipe::slam
