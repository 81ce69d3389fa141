// The BoW vocabulary reader (plugins/slam/features/bow_vocabulary.cpp). The checksum is
// recomputed over the input (fuzz_support.hpp says why). Any bytes give a
// vocabulary or a DataError; a vocabulary loaded must turn descriptors into
// words without reading outside its tree.
#include <cstdlib>

#include <opencv2/core.hpp>

#include "features/bow_vocabulary.hpp"
#include "fuzz_support.hpp"
#include "mspipe/error.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) { return 0; }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  mspipe::fuzz::fix_checksum(bytes);
  const auto file = mspipe::fuzz::scratch_dir() / "vocabulary.msvoc";
  mspipe::fuzz::write_file(file, bytes);
  try {
    const auto v = mspipe::slam::BowVocabulary::load(file.string());
    // Descriptors of all-zero, all-one and alternating bits reach different leaves.
    cv::Mat descriptors(3, 32, CV_8U);
    descriptors.row(0).setTo(0x00);
    descriptors.row(1).setTo(0xFF);
    descriptors.row(2).setTo(0x55);
    mspipe::slam::BowVector bow;
    mspipe::slam::FeatureVector features;
    v.transform(descriptors, &bow, &features);
    for (const auto& [word, weight] : bow)
      if (word >= v.size() || !(weight >= 0.0 && weight <= 1.0 + 1e-9)) std::abort();
  } catch (const mspipe::DataError& e) {
    mspipe::fuzz::report(e);
  }
  return 0;
}
