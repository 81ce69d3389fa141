// The TUM trajectory reader (core/src/tum.cpp): any bytes give a trajectory
// or a DataError, and a trajectory read holds only finite, unit rotations.
#include <cmath>
#include <cstdlib>

#include "fuzz_support.hpp"
#include "mspipe/error.hpp"
#include "mspipe/io/tum.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) { return 0; }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = mspipe::fuzz::scratch_dir() / "trajectory.txt";
  mspipe::fuzz::write_file(file, std::string(reinterpret_cast<const char*>(data), size));
  try {
    const mspipe::Trajectory t = mspipe::read_tum_trajectory(file);
    for (const auto& p : t.poses) {
      // What the reader promises: finite values, rotations normalised.
      if (!std::isfinite(p.timestamp) || !p.T_world_camera.matrix().allFinite()) std::abort();
      if (std::abs(p.T_world_camera.linear().determinant() - 1.0) > 1e-6) std::abort();
    }
  } catch (const mspipe::DataError& e) {
    mspipe::fuzz::report(e);
  }
  return 0;
}
