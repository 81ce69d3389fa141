// Pipeline validation time against the number of nodes (issue 24: it was
// quadratic, 15k nodes 1.9 s, 60k 21 s). A chain source -> forward x N ->
// sink, declared in reverse order so the topological sort has work to do,
// parsed and checked as `mspipe validate` does. Prints ms and us per node for
// each size: linear when us per node stays flat.
//
//   mspipe_bench_pipeline_validation [--max-nodes N]   (default 240000, doubling from 15000)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <sstream>

#include "mspipe/payloads/scalar.hpp"
#include "mspipe/runtime/pipeline.hpp"
#include "mspipe/runtime/registry.hpp"

using namespace mspipe;

namespace {

struct Source : Stage {
  static StageSpec spec() { return StageSpec("bench.source", "emits").output<Scalar>("out", "items"); }
  Flow process(const Inputs&, Outputs&) override { return Flow::kEndOfStream; }
};
struct Forward : Stage {
  static StageSpec spec() {
    return StageSpec("bench.forward", "forwards").input<Scalar>("in", "in").output<Scalar>("out", "out");
  }
  Flow process(const Inputs&, Outputs&) override { return Flow::kContinue; }
};
struct Sink : Stage {
  static StageSpec spec() { return StageSpec("bench.sink", "takes").input<Scalar>("in", "in"); }
  Flow process(const Inputs&, Outputs&) override { return Flow::kContinue; }
};
template <class S>
std::unique_ptr<Stage> make() {
  return std::make_unique<S>();
}

std::string chain(int n) {
  std::ostringstream y;
  y << "mspipe: 1\nnodes:\n  sink: {type: bench.sink}\n";
  for (int k = n - 1; k >= 0; --k) y << "  f" << k << ": {type: bench.forward}\n";
  y << "  src: {type: bench.source}\nedges:\n  - f" << n - 1 << ".out -> sink.in\n";
  for (int k = n - 1; k >= 1; --k) y << "  - f" << k - 1 << ".out -> f" << k << ".in\n";
  y << "  - src.out -> f0.in\n";
  return y.str();
}

}  // namespace

int main(int argc, char** argv) {
  int max_nodes = 240000;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--max-nodes") && i + 1 < argc) {
      max_nodes = std::atoi(argv[++i]);
    } else {
      std::cerr << "usage: mspipe_bench_pipeline_validation [--max-nodes N]\n";
      return 2;
    }
  }
  Registry registry;
  registry.add(&Source::spec, &make<Source>);
  registry.add(&Forward::spec, &make<Forward>);
  registry.add(&Sink::spec, &make<Sink>);
  std::printf("%10s %10s %12s %12s\n", "nodes", "MB", "validate_ms", "us_per_node");
  for (int n = 15000; n <= max_nodes; n *= 2) {
    const std::string yaml = chain(n);
    const auto t0 = std::chrono::steady_clock::now();
    Diagnostics diags;
    const Pipeline p = parse_pipeline(yaml, "bench.yaml", {}, registry, diags);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (diags.has_errors() || p.topological_order.size() != p.nodes.size()) {
      diags.print(std::cerr);
      return 1;
    }
    std::printf("%10d %10.1f %12.1f %12.2f\n", n + 2, yaml.size() / 1e6, ms, 1000.0 * ms / (n + 2));
  }
  return 0;
}
