// The SLAM map-file loader (plugins/slam/map_files/map_file.cpp), against the
// repository's vocabulary. Before loading, the harness writes into the input
// what a fuzzer cannot guess: the file size of the preamble, the vocabulary's
// fingerprint and word count in the header (when the header is long enough
// to hold them), and the checksum (fuzz_support.hpp says why). Any bytes give
// a map or a DataError; an error leaves the map empty, as documented.
#include <cstdlib>
#include <cstring>

#include "fuzz_support.hpp"
#include "map_files/map_file.hpp"
#include "mspipe/error.hpp"

#ifndef MSPIPE_FUZZ_VOCABULARY
#error "define MSPIPE_FUZZ_VOCABULARY (the path of a .msvoc file)"
#endif

namespace {
const mspipe::slam::BowVocabulary* vocabulary = nullptr;

std::uint32_t get_u32(const std::string& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i)
    v |= std::uint32_t{static_cast<std::uint8_t>(b[at + static_cast<std::size_t>(i)])} << (8 * i);
  return v;
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  vocabulary = new mspipe::slam::BowVocabulary(mspipe::slam::BowVocabulary::load(MSPIPE_FUZZ_VOCABULARY));
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  // Offsets of the layout at the top of map_file.cpp: magic 8, version 4, size 8;
  // mode 1, width and height 8, fx fy cx cy 32, distortion model 1, then the
  // coefficient count (u32) and its f64 values, baseline and th_depth 16,
  // levels 4, factor 8, then the vocabulary's fingerprint and word count.
  if (bytes.size() >= 20) mspipe::fuzz::put_u64(bytes, 12, bytes.size());
  if (bytes.size() >= 66) {
    const std::uint64_t at = 66 + 8ull * get_u32(bytes, 62) + 28;
    if (at + 16 <= bytes.size()) {
      mspipe::fuzz::put_u64(bytes, static_cast<std::size_t>(at), mspipe::slam::vocabulary_fingerprint(*vocabulary));
      mspipe::fuzz::put_u64(bytes, static_cast<std::size_t>(at + 8), vocabulary->size());
    }
  }
  mspipe::fuzz::fix_checksum(bytes);
  const auto file = mspipe::fuzz::scratch_dir() / "map.msmap";
  mspipe::fuzz::write_file(file, bytes);
  mspipe::slam::Map map;
  try {
    (void)mspipe::slam::load_map(file.string(), map, *vocabulary);
  } catch (const mspipe::DataError& e) {
    mspipe::fuzz::report(e);
    std::lock_guard<std::mutex> lock(map.mutex());
    if (map.num_keyframes() != 0 || map.num_points() != 0) std::abort();
  }
  return 0;
}
