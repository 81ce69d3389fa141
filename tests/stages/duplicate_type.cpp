// Offers a stage type that the util plugin already offers: loading both is an error.
#include "mspipe/plugin.hpp"

namespace {
class Impostor : public mspipe::Stage {
 public:
  static mspipe::StageSpec spec() {
    return mspipe::StageSpec("util.passthrough", "A second stage type of the same name")
        .input_any("in", "any")
        .output_same_as("out", "in", "same");
  }
  mspipe::Flow process(const mspipe::Inputs&, mspipe::Outputs&) override { return mspipe::Flow::kContinue; }
};
}  // namespace

MSPIPE_STAGE(Impostor)
MSPIPE_PLUGIN("duplicate", "1.0.0")
