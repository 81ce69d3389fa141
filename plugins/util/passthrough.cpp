#include "mspipe/plugin.hpp"

namespace mspipe::util {
namespace {

// Forwards every packet unchanged: for tapping a stream, and for measuring the
// framework's own per-item cost (bench/).
class Passthrough : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("util.passthrough", "Forwards every item unchanged")
        .input_any("in", "any stream")
        .output_same_as("out", "in", "the same items");
  }
  Flow process(const Inputs& in, Outputs& out) override {
    out.emit_packet(std::size_t{0}, *in.packet(std::size_t{0}));
    return Flow::kContinue;
  }
};

}  // namespace
}  // namespace mspipe::util

MSPIPE_STAGE(mspipe::util::Passthrough)
