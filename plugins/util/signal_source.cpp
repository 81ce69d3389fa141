#include <chrono>
#include <cmath>
#include <thread>

#include "mspipe/payloads/scalar.hpp"
#include "mspipe/plugin.hpp"
#include "mspipe/realtime_pacer.hpp"
#include "signal.hpp"

namespace mspipe::util {

namespace {

class SignalSource : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("util.signal", "Synthetic 1-D signal: ramp, or a sinusoid with noise (breathing-like)")
        .output<Scalar>("samples", "one value per sample, stamped index / rate_hz")
        .param(ParamSpec::text("kind", "sine").one_of({"sine", "ramp"}).help("waveform"))
        .param(ParamSpec::integer("count", 300).min(0).help("number of samples"))
        .param(ParamSpec::real("rate_hz", 30).greater_than(0).unit("Hz").help("sample rate"))
        .param(ParamSpec::real("amplitude", 1.0).help("sine amplitude"))
        .param(ParamSpec::real("frequency_hz", 0.25).min(0).unit("Hz").help("sine frequency"))
        .param(ParamSpec::real("offset", 0.0).help("added to every sample"))
        .param(ParamSpec::real("noise_std", 0.0).min(0).help("standard deviation of Gaussian noise"))
        .param(ParamSpec::integer("seed", 1).min(0).help("noise seed (runs are reproducible)"))
        .param(ParamSpec::flag("realtime", false).help("pace samples at rate_hz instead of as fast as possible"));
  }

  void configure(const Params& p) override {
    SignalOptions o;
    o.kind = p.text("kind");
    o.rate_hz = p.real("rate_hz");
    o.amplitude = p.real("amplitude");
    o.frequency_hz = p.real("frequency_hz");
    o.offset = p.real("offset");
    o.noise_std = p.real("noise_std");
    o.seed = static_cast<std::uint64_t>(p.integer("seed"));
    generator_ = std::make_unique<SignalGenerator>(o);
    count_ = static_cast<std::uint64_t>(p.integer("count"));
    realtime_ = p.flag("realtime");
    context().expect_items(count_);
  }

  Flow process(const Inputs&, Outputs& out) override {
    if (index_ >= count_ || context().stop_requested()) return Flow::kEndOfStream;
    if (realtime_) pacer_.wait_until_due(generator_->timestamp(index_));
    const double t = generator_->timestamp(index_);
    out.emit("samples", Scalar{generator_->next(index_)}, t);
    ++index_;
    return Flow::kContinue;
  }

 private:
  std::unique_ptr<SignalGenerator> generator_;
  std::uint64_t count_ = 0, index_ = 0;
  bool realtime_ = false;
  RealtimePacer pacer_;
};

}  // namespace
}  // namespace mspipe::util

MSPIPE_STAGE(mspipe::util::SignalSource)
