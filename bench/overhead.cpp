// The framework's own cost: a source, a chain of trivial pass-through stages
// and a sink, over many small items, sequential and parallel. Every stage does
// nothing but forward, so the time is the scheduler's (queues, timing, type
// checks, shared_ptr traffic). Prints ns per item per stage.
//
//   mspipe_bench_overhead [--items N] [--stages K] [--repeats R]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <sstream>

#include "mspipe/payloads/scalar.hpp"
#include "mspipe/runtime/pipeline.hpp"
#include "mspipe/runtime/registry.hpp"
#include "mspipe/runtime/runner.hpp"

using namespace mspipe;

namespace {

std::int64_t g_items = 100000;

// Emits the same immutable value again and again (no allocation per item).
class Source : public Stage {
 public:
  static StageSpec spec() { return StageSpec("bench.source", "emits items").output<Scalar>("out", "items"); }
  Flow process(const Inputs&, Outputs& out) override {
    if (i_++ >= g_items) return Flow::kEndOfStream;
    out.emit_packet(std::size_t{0}, packet_);
    return Flow::kContinue;
  }

 private:
  std::int64_t i_ = 0;
  Packet packet_ = Packet::of<Scalar>(std::make_shared<const Scalar>(Scalar{1.0}), 0.0);
};

class Forward : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("bench.forward", "forwards").input<Scalar>("in", "in").output<Scalar>("out", "out");
  }
  Flow process(const Inputs& in, Outputs& out) override {
    out.emit_packet(std::size_t{0}, *in.packet(std::size_t{0}));
    return Flow::kContinue;
  }
};

class Sink : public Stage {
 public:
  static StageSpec spec() { return StageSpec("bench.sink", "counts").input<Scalar>("in", "in"); }
  Flow process(const Inputs&, Outputs&) override {
    ++n_;
    return Flow::kContinue;
  }
  void finish(Outputs&) override { context().metric("count", static_cast<double>(n_)); }

 private:
  std::int64_t n_ = 0;
};

template <class S>
std::unique_ptr<Stage> make() {
  return std::make_unique<S>();
}

}  // namespace

int main(int argc, char** argv) {
  int stages = 10, repeats = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--items"))
      g_items = std::atoll(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--stages"))
      stages = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--repeats"))
      repeats = std::atoi(argv[i + 1]);
    else {
      std::cerr << "usage: mspipe_bench_overhead [--items N] [--stages K] [--repeats R]\n";
      return 2;
    }
  }
  Registry registry;
  registry.add(&Source::spec, &make<Source>);
  registry.add(&Forward::spec, &make<Forward>);
  registry.add(&Sink::spec, &make<Sink>);

  std::ostringstream yaml;
  yaml << "mspipe: 1\nnodes:\n  src: {type: bench.source}\n";
  for (int k = 0; k < stages; ++k) yaml << "  f" << k << ": {type: bench.forward}\n";
  yaml << "  sink: {type: bench.sink}\nedges:\n  - src.out -> f0.in\n";
  for (int k = 1; k < stages; ++k) yaml << "  - f" << k - 1 << ".out -> f" << k << ".in\n";
  yaml << "  - f" << stages - 1 << ".out -> sink.in\n";
  Diagnostics diags;
  const Pipeline pipeline = parse_pipeline(yaml.str(), "bench.yaml", {}, registry, diags);
  if (diags.has_errors()) {
    diags.print(std::cerr);
    return 1;
  }

  std::printf("chain: source -> %d pass-through stages -> sink, %lld items, median of %d runs\n", stages,
              static_cast<long long>(g_items), repeats);
  std::printf("%-12s %12s %16s %22s\n", "mode", "wall (s)", "items/s", "ns per item per stage");
  for (bool sequential : {true, false}) {
    std::vector<double> walls;
    for (int r = 0; r < repeats; ++r) {
      RunOptions o;
      o.sequential = sequential;
      o.quiet = true;
      o.out_dir = std::filesystem::temp_directory_path() / "mspipe-bench";
      const auto t0 = std::chrono::steady_clock::now();
      const RunResult result = run_pipeline(pipeline, registry, o);
      walls.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      if (result.status != RunResult::Status::kOk) {
        std::cerr << "run failed: " << result.message << "\n";
        return 1;
      }
    }
    std::sort(walls.begin(), walls.end());
    const double wall = walls[walls.size() / 2];
    // Per stage: the pass-through stages plus the sink each handle every item.
    const double per = wall / static_cast<double>(g_items) / (stages + 1) * 1e9;
    std::printf("%-12s %12.3f %16.0f %22.0f\n", sequential ? "sequential" : "parallel", wall, g_items / wall, per);
  }
  return 0;
}
