#include <cmath>

#include "mspipe/payloads/scalar.hpp"
#include "mspipe/plugin.hpp"
#include "running_statistics.hpp"

namespace mspipe::util {
namespace {

class Statistics : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("util.statistics", "Count, mean, standard deviation, min and max of a scalar stream")
        .description(
            "Reports <node>.count, .mean, .std, .min, .max into metrics.json at end of stream. With "
            "fail_above set, a mean above it fails the run's quality gate (exit 3).")
        .input<Scalar>("in", "values")
        .param(ParamSpec::real("fail_above").optional().help("quality gate: fail when the mean exceeds this"));
  }
  void configure(const Params& p) override {
    if (p.has("fail_above")) fail_above_ = p.real("fail_above");
  }
  Flow process(const Inputs& in, Outputs&) override {
    stats_.add(in.get<Scalar>(std::size_t{0})->value);
    return Flow::kContinue;
  }
  void finish(Outputs&) override {
    auto& ctx = context();
    ctx.metric("count", static_cast<double>(stats_.count()));
    ctx.metric("mean", stats_.mean());
    ctx.metric("std", std::sqrt(stats_.variance()));
    ctx.metric("min", stats_.min());
    ctx.metric("max", stats_.max());
    if (!std::isnan(fail_above_) && stats_.mean() > fail_above_)
      ctx.fail_quality_gate("mean " + std::to_string(stats_.mean()) + " is above fail_above " +
                            std::to_string(fail_above_));
  }

 private:
  RunningStatistics stats_;
  double fail_above_ = std::nan("");
};

}  // namespace
}  // namespace mspipe::util

MSPIPE_STAGE(mspipe::util::Statistics)
