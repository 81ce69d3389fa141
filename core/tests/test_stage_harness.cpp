// The stage test harness (mspipe/testing/stage_harness.hpp) around the test
// stages: parameters checked as a pipeline's, latched and optional inputs,
// sources, outputs at end of stream, metrics, gates and artifacts.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "mspipe/error.hpp"
#include "mspipe/payloads/pose.hpp"
#include "mspipe/payloads/scalar.hpp"
#include "mspipe/testing/stage_harness.hpp"
#include "test_support.hpp"

namespace mspipe::testing {
namespace {

std::vector<double> values(const std::vector<std::shared_ptr<const Scalar>>& v) {
  std::vector<double> out;
  for (const auto& s : v) out.push_back(s->value);
  return out;
}

// A stage class of the test itself, made by the harness (StageHarness::of).
class Doubler : public Stage {
 public:
  static StageSpec spec() {
    return StageSpec("test.doubler", "in x factor")
        .input<Scalar>("in", "numbers")
        .output<Scalar>("out", "scaled")
        .param(ParamSpec::real("factor", 2.0).range(-10, 10));
  }
  void configure(const Params& p) override { factor_ = p.real("factor"); }
  Flow process(const Inputs& in, Outputs& out) override {
    out.emit("out", Scalar{in.get<Scalar>("in")->value * factor_}, in.timestamp("in"));
    return Flow::kContinue;
  }

 private:
  double factor_ = 1;
};

TEST(StageHarness, AStageClassIsMadeAndConfiguredFromItsSpec) {
  auto h = StageHarness::of<Doubler>();
  h.set("factor", 3.0);
  h.push("in", Scalar{2.0}, 0.25);
  h.finish();
  EXPECT_EQ(values(h.outputs<Scalar>("out")), (std::vector<double>{6.0}));
  EXPECT_DOUBLE_EQ(h.packets("out")[0].timestamp, 0.25);
  auto bad = StageHarness::of<Doubler>();
  bad.set("factor", 11.0);
  EXPECT_THROW(bad.configure(), ConfigError);
}

TEST(StageHarness, ASourceRunsToTheEndOfItsStream) {
  auto h = StageHarness::from(test_registry(), "test.counter");
  h.set("count", std::int64_t{4}).set("scale", 0.5).configure();
  EXPECT_EQ(h.run_source(), 5u);  // four items, then the call that ends the stream
  h.finish();
  EXPECT_EQ(values(h.outputs<Scalar>("out")), (std::vector<double>{0, 0.5, 1, 1.5}));
  EXPECT_DOUBLE_EQ(h.packets("out")[3].timestamp, 3.0);
  EXPECT_EQ(h.run_source(), 0u);  // ended
}

TEST(StageHarness, ParametersAreCheckedAsAPipelinesAre) {
  auto h = StageHarness::from(test_registry(), "test.counter");
  h.set("count", std::int64_t{-1});
  try {
    h.configure();
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("'count' = -1 is below the minimum 0"), std::string::npos) << e.what();
  }
  auto probe = StageHarness::from(test_registry(), "test.params");
  EXPECT_THROW(probe.configure(), ConfigError);  // 'dataset' is required
  EXPECT_THROW(StageHarness::from(test_registry(), "test.counter").set("cuont", std::int64_t{1}), UsageError);
  EXPECT_THROW(StageHarness::from(test_registry(), "test.nothing"), UsageError);
}

TEST(StageHarness, LatchedInputsStayAndOptionalOnesMayBeLeftOut) {
  auto h = StageHarness::from(test_registry(), "test.offset");
  h.latch("offset", Scalar{10.0});
  h.push("in", Scalar{1.0}, 0.5);
  h.push_packets({{"in", Packet::of<Scalar>(std::make_shared<const Scalar>(Scalar{2.0}), 1.0)},
                  {"extra", Packet::of<Scalar>(std::make_shared<const Scalar>(Scalar{100.0}), 1.0)}});
  EXPECT_EQ(values(h.outputs<Scalar>("out")), (std::vector<double>{11, 112}));
  EXPECT_DOUBLE_EQ(h.packets("out")[0].timestamp, 0.5);
  // Misuse is named: a latched input pushed, a stream latched, a wrong type, a missing required input.
  EXPECT_THROW(h.push("offset", Scalar{1.0}), UsageError);
  EXPECT_THROW(h.latch("in", Scalar{1.0}), UsageError);
  EXPECT_THROW(h.push("in", CameraPose{}), UsageError);
  auto without = StageHarness::from(test_registry(), "test.offset");
  EXPECT_THROW(without.push("in", Scalar{1.0}), UsageError);  // no offset latched
  EXPECT_THROW((void)h.outputs<CameraPose>("out"), UsageError);
}

TEST(StageHarness, FinishMetricsGatesAndArtifacts) {
  auto buffered = StageHarness::from(test_registry(), "test.buffer_until_end");
  for (int i = 0; i < 3; ++i) buffered.push("in", Scalar{double(i)}, i);
  EXPECT_TRUE(buffered.packets("out").empty());  // held until the end of the stream
  buffered.finish().finish();                    // once
  EXPECT_EQ(values(buffered.outputs<Scalar>("out")), (std::vector<double>{0, 1, 2}));
  EXPECT_EQ(values(buffered.outputs<Scalar>("sum")), (std::vector<double>{3}));

  std::filesystem::path folder;
  {
    auto sink = StageHarness::from(test_registry(), "test.collect");
    sink.set("file", std::string("values.txt")).set("gate_max_sum", 2.0).named("collector").configure();
    for (double v : {1.0, 2.0}) sink.push("in", Scalar{v});
    sink.finish();
    EXPECT_EQ(sink.metric("count"), 2.0);
    EXPECT_EQ(sink.metric("sum"), 3.0);
    EXPECT_FALSE(sink.metric("nothing").has_value());
    ASSERT_EQ(sink.failed_gates().size(), 1u);
    EXPECT_EQ(sink.failed_gates()[0], "sum above gate_max_sum");
    std::ifstream in(sink.artifact("values.txt"));
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_EQ(text.str(), "1\n2\n");
    folder = sink.artifact("");
    EXPECT_TRUE(std::filesystem::exists(folder));
  }
  EXPECT_FALSE(std::filesystem::exists(folder));  // the temporary folder goes with the harness

  // The stage's own error at end of stream reaches the test, named as in a run.
  auto short_stream = StageHarness::from(test_registry(), "test.collect");
  short_stream.set("min_count", std::int64_t{5}).named("collector");
  short_stream.push("in", Scalar{1.0});
  try {
    short_stream.finish();
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("node 'collector': only 1 items"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mspipe::testing
