// The pipeline loader and validator (core/src/pipeline.cpp, yaml_checks.cpp)
// against the stage types of the real plugins: any bytes give a pipeline or
// diagnostics, never an exception (the CLI would exit 1 instead of 78). A
// pipeline that validates is also written back out (resolved YAML, graphs),
// as `mspipe run` and `mspipe graph` do.
//
// The plugins come from MSPIPE_FUZZ_PLUGIN_DIR (environment, else the
// build's): the fuzz build loads the ordinary build's plugins, whose only
// link to the core is its ABI version, rather than rebuilding them all.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <vector>

#include "fuzz_support.hpp"
#include "mspipe/error.hpp"
#include "mspipe/runtime/pipeline.hpp"

#ifndef MSPIPE_FUZZ_PLUGIN_DIR
#error "define MSPIPE_FUZZ_PLUGIN_DIR"
#endif

namespace {
mspipe::Registry* registry = nullptr;
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  registry = new mspipe::Registry;
  const char* env = std::getenv("MSPIPE_FUZZ_PLUGIN_DIR");
  const std::filesystem::path dir = env ? env : MSPIPE_FUZZ_PLUGIN_DIR;
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("mspipe_", 0) == 0 && e.path().extension() == ".so") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  // One plugin that does not load leaves fewer stage types, not no fuzzing.
  for (const auto& f : files) {
    try {
      registry->load_file(f);
    } catch (const mspipe::Error& e) {
      std::fprintf(stderr, "fuzz_pipeline: %s\n", e.what());
    }
  }
  std::fprintf(stderr, "fuzz_pipeline: %zu stage types from %zu plugin files in %s\n", registry->type_names().size(),
               files.size(), dir.c_str());
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  mspipe::PipelineOverrides overrides;
  overrides.working_dir = mspipe::fuzz::scratch_dir();
  mspipe::Diagnostics diags;
  const mspipe::Pipeline p =
      mspipe::parse_pipeline(text, mspipe::fuzz::scratch_dir() / "fuzz.yaml", overrides, *registry, diags);
  std::ostringstream messages;  // the printing escapes what the file held
  diags.print(messages);
  if (!diags.has_errors()) {
    (void)mspipe::resolved_yaml(p);
    (void)mspipe::graph_text(p);
    (void)mspipe::graph_dot(p);
    if (p.topological_order.size() != p.nodes.size()) std::abort();  // a valid graph is sorted whole
  }
  return 0;
}
