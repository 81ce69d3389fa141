// Stages used by the framework's own tests: compiled into the test plugin
// (mspipe_testing.so, for the CLI tests) and into the unit-test executables
// (registered in-process). Each exercises one scheduling behaviour.
#include <chrono>
#include <cmath>
#include <random>
#include <sstream>
#include <thread>

#include "mspipe/artifact.hpp"
#include "mspipe/payloads/frame.hpp"
#include "mspipe/payloads/pose.hpp"
#include "mspipe/payloads/scalar.hpp"
#include "mspipe/plugin.hpp"

namespace mspipe::testing {
namespace {

double value_of(const Inputs& in, const char* port) { return in.get<Scalar>(port)->value; }

// Emits 0, 1, ..., count-1, stamped with the index.
class Counter : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("test.counter", "Emits count integers")
        .output<Scalar>("out", "0 .. count-1")
        .param(ParamSpec::integer("count", 10).min(0).help("how many"))
        .param(ParamSpec::real("scale", 1.0).help("multiplies each value"))
        .param(ParamSpec::integer("sleep_us", 0).min(0).unit("us").help("pause before each item"));
  }
  void configure(const Params& p) override {
    count_ = p.integer("count");
    scale_ = p.real("scale");
    sleep_us_ = p.integer("sleep_us");
    context().expect_items(static_cast<std::uint64_t>(count_));
  }
  Flow process(const Inputs&, Outputs& out) override {
    if (i_ >= count_ || context().stop_requested()) return Flow::kEndOfStream;
    if (sleep_us_ > 0) std::this_thread::sleep_for(std::chrono::microseconds(sleep_us_));
    out.emit("out", Scalar{scale_ * static_cast<double>(i_)}, static_cast<double>(i_));
    ++i_;
    return Flow::kContinue;
  }

 private:
  std::int64_t count_ = 0, i_ = 0, sleep_us_ = 0;
  double scale_ = 1;
};

// Zips two streams: out = a + b.
class Add : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("test.add", "a + b, one item from each input per call")
        .input<Scalar>("a", "first stream")
        .input<Scalar>("b", "second stream")
        .output<Scalar>("out", "sums");
  }
  Flow process(const Inputs& in, Outputs& out) override {
    out.emit("out", Scalar{value_of(in, "a") + value_of(in, "b")}, in.timestamp("a"));
    return Flow::kContinue;
  }
};

// A stream plus a latched value: out = in + offset; with an optional stream `extra` zipped in.
class Offset : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("test.offset", "in + the latched offset")
        .input<Scalar>("in", "stream")
        .input<Scalar>("offset", "one value for the whole stream", kPortLatched)
        .input<Scalar>("extra", "optional second stream", kPortOptional)
        .output<Scalar>("out", "offset stream");
  }
  Flow process(const Inputs& in, Outputs& out) override {
    double v = value_of(in, "in") + value_of(in, "offset");
    if (auto e = in.get<Scalar>("extra")) v += e->value;
    out.emit("out", Scalar{v}, in.timestamp("in"));
    return Flow::kContinue;
  }
};

// Emits nothing until end of stream, then everything it saw (or just the sum).
class BufferUntilEnd : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("test.buffer_until_end", "Holds every item and emits them at end of stream")
        .input<Scalar>("in", "stream")
        .output<Scalar>("out", "the same items, all at finish")
        .output<Scalar>("sum", "their sum, at finish");
  }
  Flow process(const Inputs& in, Outputs&) override {
    held_.push_back(*in.packet("in"));
    return Flow::kContinue;
  }
  void finish(Outputs& out) override {
    double sum = 0;
    for (const auto& p : held_) {
      sum += std::static_pointer_cast<const Scalar>(p.data)->value;
      out.emit_packet("out", p);
    }
    out.emit("sum", Scalar{sum});
  }

 private:
  std::vector<Packet> held_;
};

// Forwards, after a pseudo-random pause (shakes thread timing in parallel runs).
class Jitter : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("test.jitter", "Forwards after a random pause")
        .input_any("in", "stream")
        .output_same_as("out", "in", "the same items")
        .param(ParamSpec::integer("max_us", 200).min(0).unit("us").help("longest pause"))
        .param(ParamSpec::integer("seed", 1).help("pause sequence seed"));
  }
  void configure(const Params& p) override {
    max_us_ = p.integer("max_us");
    rng_.seed(static_cast<unsigned>(p.integer("seed")));
  }
  Flow process(const Inputs& in, Outputs& out) override {
    if (max_us_ > 0) std::this_thread::sleep_for(std::chrono::microseconds(rng_() % (max_us_ + 1)));
    out.emit_packet("out", *in.packet("in"));
    return Flow::kContinue;
  }

 private:
  std::int64_t max_us_ = 0;
  std::mt19937 rng_;
};

// Records the stream: count, sum, an order-sensitive checksum (metrics) and
// optionally a text artifact.
class Collect : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("test.collect", "Sink: count, sum and order checksum of a stream")
        .input<Scalar>("in", "stream")
        .param(ParamSpec::artifact("file", "").help("artifact listing every value, one per line ('' for none)"))
        .param(ParamSpec::real("gate_max_sum").optional().help("quality gate on the sum"))
        .param(ParamSpec::integer("min_count", 0).min(0).help("finish throws with fewer items (as eval stages do)"));
  }
  void configure(const Params& p) override {
    file_ = p.text("file");
    if (p.has("gate_max_sum")) gate_ = p.real("gate_max_sum");
    min_count_ = static_cast<std::uint64_t>(p.integer("min_count"));
  }
  Flow process(const Inputs& in, Outputs&) override {
    const double v = value_of(in, "in");
    ++count_;
    sum_ += v;
    checksum_ = std::fmod(checksum_ * 31.0 + v + 1.0, 1e9);
    lines_ << v << '\n';
    return Flow::kContinue;
  }
  void finish(Outputs&) override {
    context().metric("count", static_cast<double>(count_));
    context().metric("sum", sum_);
    context().metric("checksum", checksum_);
    if (!std::isnan(gate_) && sum_ > gate_) context().fail_quality_gate("sum above gate_max_sum");
    if (!file_.empty()) write_file_atomically(context().artifact_path(file_), lines_.str());
    if (count_ < min_count_)
      throw ConfigError("node '" + context().node_name() + "': only " + std::to_string(count_) + " items");
  }

 private:
  std::string file_;
  std::uint64_t count_ = 0, min_count_ = 0;
  double sum_ = 0, checksum_ = 0, gate_ = std::nan("");
  std::ostringstream lines_;
};

// Forwards; throws when it reaches item `at`, or in configure() with `in_configure`.
class Fail : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("test.fail", "Forwards, then throws at item 'at'")
        .input<Scalar>("in", "stream")
        .output<Scalar>("out", "the items before the failure")
        .param(ParamSpec::integer("at", 3).min(0).help("index of the item that throws"))
        .param(ParamSpec::text("kind", "runtime").one_of({"runtime", "data", "config"}).help("what is thrown"))
        .param(ParamSpec::flag("in_configure", false).help("throw in configure() instead"));
  }
  void configure(const Params& p) override {
    at_ = p.integer("at");
    kind_ = p.text("kind");
    if (p.flag("in_configure")) raise();
  }
  Flow process(const Inputs& in, Outputs& out) override {
    if (seen_++ == at_) raise();
    out.emit_packet("out", *in.packet("in"));
    return Flow::kContinue;
  }

 private:
  void raise() const {
    if (kind_ == "data") throw DataError("input.txt", 7, "expected 8 columns, found 3");
    if (kind_ == "config") throw ConfigError("'at' and 'kind' disagree");
    throw std::runtime_error("deliberate failure at item " + std::to_string(at_));
  }
  std::int64_t at_ = 0, seen_ = 0;
  std::string kind_;
};

// Writes an artifact slowly at finish (chunks with pauses): the interrupted-run tests kill it mid-write.
class SlowWriter : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("test.slow_writer", "Writes an artifact in slow chunks at end of stream")
        .input<Scalar>("in", "stream")
        .param(ParamSpec::artifact("file", "slow.txt").help("artifact name"))
        .param(ParamSpec::integer("chunks", 20).min(1).help("number of chunks"))
        .param(ParamSpec::integer("chunk_ms", 100).min(0).unit("ms").help("pause after each chunk"));
  }
  void configure(const Params& p) override {
    file_ = p.text("file");
    chunks_ = p.integer("chunks");
    chunk_ms_ = p.integer("chunk_ms");
  }
  Flow process(const Inputs&, Outputs&) override {
    ++items_;
    return Flow::kContinue;
  }
  void finish(Outputs&) override {
    AtomicFile f(context().artifact_path(file_));
    for (std::int64_t c = 0; c < chunks_; ++c) {
      f.stream() << "chunk " << c << " of " << chunks_ << " (" << items_ << " items)\n" << std::flush;
      std::this_thread::sleep_for(std::chrono::milliseconds(chunk_ms_));
    }
    f.stream() << "complete\n";
    f.commit();
  }

 private:
  std::string file_;
  std::int64_t chunks_ = 1, chunk_ms_ = 0, items_ = 0;
};

// Ports of other payload types, for type-mismatch tests.
class PoseSink : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("test.pose_sink", "Takes camera poses and frames")
        .input<CameraPose>("poses", "poses")
        .input<Frame>("frames", "frames", kPortOptional)
        .output_same_as("echo", "poses", "the poses again");
  }
  Flow process(const Inputs& in, Outputs& out) override {
    out.emit_packet("echo", *in.packet("poses"));
    return Flow::kContinue;
  }
};

// Every parameter type and constraint, for validation tests.
class ParamsProbe : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("test.params", "Declares one parameter of every kind")
        .input<Scalar>("in", "stream", kPortOptional)
        .param(ParamSpec::integer("features", 1000).range(100, 20000).help("feature budget"))
        .param(ParamSpec::real("ratio", 0.45).range(0, 1).help("selection threshold"))
        .param(ParamSpec::real("rate_hz", 30).greater_than(0).unit("Hz").help("frame rate"))
        .param(ParamSpec::text("mode", "monocular").one_of({"monocular", "stereo", "rgbd"}).help("sensor"))
        .param(ParamSpec::flag("verbose", false).help("log more"))
        .param(ParamSpec::path("dataset").help("dataset folder (required)"))
        .param(ParamSpec::path("output", "out/result.txt").help("where to write"))
        .param(ParamSpec::texts("cameras", {"cam0"}).one_of({"cam0", "cam1"}).length(1, 2).help("cameras"))
        .param(ParamSpec::reals("origin", {0, 0, 0}).length(3, 3).unit("m").help("a point"))
        .param(ParamSpec::integers("levels", {8}).min(1).help("pyramid levels"));
  }
  Flow process(const Inputs&, Outputs&) override { return Flow::kContinue; }
};

}  // namespace
}  // namespace mspipe::testing

MSPIPE_STAGE(mspipe::testing::Counter)
MSPIPE_STAGE(mspipe::testing::Add)
MSPIPE_STAGE(mspipe::testing::Offset)
MSPIPE_STAGE(mspipe::testing::BufferUntilEnd)
MSPIPE_STAGE(mspipe::testing::Jitter)
MSPIPE_STAGE(mspipe::testing::Collect)
MSPIPE_STAGE(mspipe::testing::Fail)
MSPIPE_STAGE(mspipe::testing::SlowWriter)
MSPIPE_STAGE(mspipe::testing::PoseSink)
MSPIPE_STAGE(mspipe::testing::ParamsProbe)
