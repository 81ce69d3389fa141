// Helpers for the core's unit tests: an in-process registry holding the test
// stages (tests/stages/test_stages.cpp) and a pipeline parsed from text.
#pragma once

#include <cmath>
#include <filesystem>
#include <string>

#include "mspipe/plugin.hpp"
#include "mspipe/runtime/pipeline.hpp"
#include "mspipe/runtime/registry.hpp"
#include "mspipe/runtime/runner.hpp"
#include "scratch_dir.hpp"

namespace mspipe::testing {

inline const Registry& test_registry() {
  static Registry* registry = [] {
    auto* r = new Registry;
    for (const auto& s : detail::plugin_stage_list()) r->add(s.spec, s.factory, "(test stages)");
    return r;
  }();
  return *registry;
}

struct Parsed {
  Pipeline pipeline;
  Diagnostics diags;
  std::string text() const {
    std::string out;
    for (const auto& d : diags.sorted()) out += format_diagnostic(d) + "\n";
    return out;
  }
};

inline Parsed parse(const std::string& yaml, const PipelineOverrides& overrides = {},
                    const std::filesystem::path& file = "/pipelines/test.yaml") {
  Parsed p;
  p.pipeline = parse_pipeline(yaml, file, overrides, test_registry(), p.diags);
  return p;
}

inline std::filesystem::path temp_dir(const std::string& name) { return mspipe::testing::scratch_dir("test-" + name); }

inline const MetricValue* find_metric(const RunResult& r, const std::string& key) {
  for (const auto& [k, v] : r.metrics)
    if (k == key) return &v;
  return nullptr;
}

inline double metric(const RunResult& r, const std::string& key) {
  const MetricValue* v = find_metric(r, key);
  if (!v || !std::holds_alternative<double>(*v)) return std::nan("");
  return std::get<double>(*v);
}

}  // namespace mspipe::testing
