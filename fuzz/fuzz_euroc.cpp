// The EuRoC/ASL folder reader (plugins/sensors/euroc_dataset.cpp): the input
// is split at "%%%" lines into mav0/cam0/sensor.yaml, mav0/cam0/data.csv and
// mav0/state_groundtruth_estimate0/data.csv of a scratch folder
// (fuzz_support.hpp). Any bytes give a sequence or a DataError naming the
// file, and ground truth of finite poses; nothing of OpenCV's FileStorage
// (cv::Exception) may escape.
#include <cmath>
#include <cstdlib>

#include "euroc_dataset.hpp"
#include "fuzz_support.hpp"
#include "mspipe/error.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) { return 0; }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto root = mspipe::fuzz::fresh_dir("euroc");
  const auto cam = root / "mav0" / "cam0";
  const auto gt = root / "mav0" / "state_groundtruth_estimate0";
  std::filesystem::create_directories(cam);
  std::filesystem::create_directories(gt);
  const std::filesystem::path files[] = {cam / "sensor.yaml", cam / "data.csv", gt / "data.csv"};
  const auto parts = mspipe::fuzz::sections(data, size, 3);
  for (std::size_t i = 0; i < parts.size(); ++i) mspipe::fuzz::write_file(files[i], parts[i]);
  try {
    mspipe::sensors::EurocSequence seq(root, {"cam0"});
    if (seq.size() == 0) std::abort();  // "no frames listed" is the reader's to say
    // Ground truth that reached the sequence is real poses: finite, with rotations.
    if (const auto t = seq.groundtruth())
      for (const auto& p : t->poses)
        if (!p.T_world_camera.matrix().allFinite() || std::abs(p.T_world_camera.linear().determinant() - 1.0) > 1e-6)
          std::abort();
  } catch (const mspipe::DataError& e) {
    mspipe::fuzz::report(e);
  }
  return 0;
}
