// Compiled with a different MSPIPE_ABI_VERSION: the core must refuse it.
#include "mspipe/payloads/scalar.hpp"
#include "mspipe/plugin.hpp"

namespace {
class AbiProbe : public mspipe::Stage {
 public:
  static mspipe::StageSpec spec() { return mspipe::StageSpec("test.abi_probe", "Never loaded"); }
  mspipe::Flow process(const mspipe::Inputs&, mspipe::Outputs&) override { return mspipe::Flow::kEndOfStream; }
};
}  // namespace

MSPIPE_STAGE(AbiProbe)
MSPIPE_PLUGIN("abi_probe", "1.0.0")
