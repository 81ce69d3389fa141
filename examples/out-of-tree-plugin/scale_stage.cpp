// example.scale: multiplies every number of a stream by a factor. A whole
// plugin: one stage, one header, and the plugin's entry.
#include <mspipe/payloads/scalar.hpp>
#include <mspipe/plugin.hpp>

namespace example {

class Scale : public mspipe::Stage {
 public:
  static mspipe::StageSpec spec() {
    return mspipe::StageSpec("example.scale", "Multiplies each number by a factor")
        .input<mspipe::Scalar>("in", "numbers")
        .output<mspipe::Scalar>("out", "scaled numbers")
        .param(mspipe::ParamSpec::real("factor", 2.0).range(-1e6, 1e6).help("multiplier"));
  }

  void configure(const mspipe::Params& params) override { factor_ = params.real("factor"); }

  mspipe::Flow process(const mspipe::Inputs& in, mspipe::Outputs& out) override {
    const double value = in.get<mspipe::Scalar>("in")->value;
    out.emit("out", mspipe::Scalar{value * factor_}, in.timestamp("in"));
    return mspipe::Flow::kContinue;
  }

 private:
  double factor_ = 1.0;
};

}  // namespace example

MSPIPE_STAGE(example::Scale)
MSPIPE_PLUGIN("example", "1.0.0")
