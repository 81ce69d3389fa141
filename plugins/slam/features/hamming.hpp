// Hamming distance between 256-bit binary descriptors, shared by the ORB
// extractor, the vocabulary and its training.
#pragma once

#include <cstdint>
#include <cstring>

namespace mspipe::slam {

/// Popcount of a ^ b over 32 bytes. SWAR popcount: branch-free and portable
/// (no -mpopcnt needed), a few nanoseconds per call.
inline int hamming_256(const std::uint8_t* a, const std::uint8_t* b) {
  std::uint64_t x[4], y[4];
  std::memcpy(x, a, 32);
  std::memcpy(y, b, 32);
  int d = 0;
  for (int i = 0; i < 4; ++i) {
    std::uint64_t v = x[i] ^ y[i];
    v = v - ((v >> 1) & 0x5555555555555555ULL);
    v = (v & 0x3333333333333333ULL) + ((v >> 2) & 0x3333333333333333ULL);
    v = (v + (v >> 4)) & 0x0F0F0F0F0F0F0F0FULL;
    d += static_cast<int>((v * 0x0101010101010101ULL) >> 56);
  }
  return d;
}

}  // namespace mspipe::slam
