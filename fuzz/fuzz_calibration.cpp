// The calibration YAML/XML reader (core/src/calibration_yaml.cpp, through
// OpenCV's FileStorage): any bytes give a calibration or a DataError naming
// the file; nothing of OpenCV's (cv::Exception) may escape.
#include <cstring>

#include "fuzz_support.hpp"
#include "mspipe/error.hpp"
#include "mspipe/io/calibration_yaml.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) { return 0; }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // FileStorage reads by content, but a file named .yaml holding XML fails
  // before its parser: name it as a user would.
  const bool xml = size >= 5 && std::memcmp(data, "<?xml", 5) == 0;
  const auto file = mspipe::fuzz::scratch_dir() / (xml ? "calibration.xml" : "calibration.yaml");
  mspipe::fuzz::write_file(file, std::string(reinterpret_cast<const char*>(data), size));
  try {
    (void)mspipe::read_calibration_file(file);
  } catch (const mspipe::DataError& e) {
    mspipe::fuzz::report(e);
  }
  return 0;
}
