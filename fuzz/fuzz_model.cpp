// The model loaders (plugins/registration/model_io.cpp, model_file_check.cpp
// in front of PCL's and VTK's readers), one harness per format: compiled with
// MSPIPE_FUZZ_MODEL_EXT ".ply", ".pcd", ".obj", ".stl" or ".vtk", as the
// loader picks its reader by the extension. Any bytes give a model or a
// DataError; a model has at least one finite vertex, one normal, colour or
// label per vertex and no face naming a vertex it does not have (made-up data is a finding too).
#include <cmath>
#include <cstdlib>

#include "fuzz_support.hpp"
#include "model_io.hpp"
#include "mspipe/error.hpp"

#ifndef MSPIPE_FUZZ_MODEL_EXT
#error "define MSPIPE_FUZZ_MODEL_EXT, e.g. \".ply\""
#endif

extern "C" int LLVMFuzzerInitialize(int*, char***) { return 0; }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = mspipe::fuzz::scratch_dir() / ("model" MSPIPE_FUZZ_MODEL_EXT);
  mspipe::fuzz::write_file(file, std::string(reinterpret_cast<const char*>(data), size));
  try {
    const mspipe::TriangleMesh mesh = mspipe::registration::load_model(file);
    bool finite = false;
    for (const auto& v : mesh.vertices) finite = finite || v.allFinite();
    if (!finite) std::abort();
    if (!mesh.consistent()) std::abort();
  } catch (const mspipe::DataError& e) {
    mspipe::fuzz::report(e);
  }
  return 0;
}
