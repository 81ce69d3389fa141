// The TUM RGB-D folder reader (plugins/sensors/tum_rgbd_dataset.cpp): the
// input is split at "%%%" lines into rgb.txt, depth.txt, groundtruth.txt and
// metadata.yaml of a scratch folder (fuzz_support.hpp). Any bytes give a
// sequence or a DataError; the frames of a sequence are in time order. The
// images are not read (the lists may name any file).
#include <cstdlib>

#include "fuzz_support.hpp"
#include "mspipe/error.hpp"
#include "tum_rgbd_dataset.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) { return 0; }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const char* const kFiles[] = {"rgb.txt", "depth.txt", "groundtruth.txt", "metadata.yaml"};
  const auto dir = mspipe::fuzz::fresh_dir("tum");
  const auto parts = mspipe::fuzz::sections(data, size, 4);
  for (std::size_t i = 0; i < parts.size(); ++i) mspipe::fuzz::write_file(dir / kFiles[i], parts[i]);
  try {
    mspipe::sensors::TumRgbdSequence seq(dir, mspipe::sensors::TumRgbdOptions{});
    if (seq.size() == 0) std::abort();  // "lists no frames" is the reader's to say
  } catch (const mspipe::DataError& e) {
    mspipe::fuzz::report(e);
  }
  return 0;
}
