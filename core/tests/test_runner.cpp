#include <gtest/gtest.h>

#include <fstream>
#include <thread>

#include "mspipe/payloads/scalar.hpp"
#include "test_support.hpp"

using namespace mspipe;
using mspipe::testing::metric;
using mspipe::testing::parse;

namespace {

RunResult run(const std::string& yaml, bool sequential, const std::string& name, std::size_t queue = 16,
              const std::atomic<bool>* stop = nullptr) {
  auto p = parse(yaml);
  EXPECT_FALSE(p.diags.has_errors()) << p.text();
  RunOptions o;
  o.sequential = sequential;
  o.out_dir = mspipe::testing::temp_dir(name + (sequential ? "-seq" : "-par"));
  o.queue_capacity = queue;
  o.keep_unconsumed = true;
  o.stop = stop;
  std::ostringstream log;
  o.log = &log;
  return run_pipeline(p.pipeline, mspipe::testing::test_registry(), o);
}

std::vector<double> values(const RunResult& r, const std::string& port) {
  std::vector<double> out;
  auto it = r.unconsumed.find(port);
  if (it == r.unconsumed.end()) return out;
  for (const auto& p : it->second) out.push_back(std::static_pointer_cast<const Scalar>(p.data)->value);
  return out;
}

// Fan-out, a zip of two branches of different speeds, a latched value, a
// stage that emits only at end of stream, and random pauses everywhere.
const char* kDiamond = R"(mspipe: 1
nodes:
  src: {type: test.counter, params: {count: 500}}
  off: {type: test.counter, params: {count: 3, scale: 100}}
  slow: {type: test.jitter, params: {max_us: 50, seed: 3}}
  fast: {type: test.jitter, params: {max_us: 0}}
  sum: {type: test.add}
  shifted: {type: test.offset}
  held: {type: test.buffer_until_end}
  late: {type: test.add}
  sink: {type: test.collect}
edges:
  - src.out -> slow.in
  - src.out -> fast.in
  - slow.out -> sum.a
  - fast.out -> sum.b
  - sum.out -> shifted.in
  - off.out -> shifted.offset
  - shifted.out -> held.in
  - held.out -> late.a
  - src.out -> late.b
  - late.out -> sink.in
)";

}  // namespace

TEST(Runner, SequentialAndParallelGiveIdenticalOutputs) {
  const RunResult seq = run(kDiamond, true, "diamond");
  ASSERT_EQ(seq.status, RunResult::Status::kOk) << seq.message;
  // sum = 2i, shifted = 2i + 200 (the last latched value), late = 3i + 200.
  const auto held = values(seq, "held.sum");
  ASSERT_EQ(held.size(), 1u);
  double expected = 0;
  for (int i = 0; i < 500; ++i) expected += 2.0 * i + 200.0;
  EXPECT_DOUBLE_EQ(held[0], expected);
  EXPECT_DOUBLE_EQ(metric(seq, "sink.count"), 500);
  for (int repeat = 0; repeat < 5; ++repeat) {
    // A tiny queue forces back-pressure; the buffered branch must not deadlock.
    const RunResult par = run(kDiamond, false, "diamond", repeat == 0 ? 1 : 4);
    ASSERT_EQ(par.status, RunResult::Status::kOk) << par.message;
    EXPECT_EQ(metric(par, "sink.count"), metric(seq, "sink.count"));
    EXPECT_EQ(metric(par, "sink.sum"), metric(seq, "sink.sum"));
    EXPECT_EQ(metric(par, "sink.checksum"), metric(seq, "sink.checksum"));
    EXPECT_EQ(values(par, "held.sum"), held);
  }
}

TEST(Runner, EndOfStreamFlushesBufferedItems) {
  const char* yaml = R"(mspipe: 1
nodes:
  src: {type: test.counter, params: {count: 25}}
  held: {type: test.buffer_until_end}
  sink: {type: test.collect, params: {file: values.txt}}
edges:
  - src.out -> held.in
  - held.out -> sink.in
)";
  for (bool sequential : {true, false}) {
    const RunResult r = run(yaml, sequential, "flush");
    ASSERT_EQ(r.status, RunResult::Status::kOk) << r.message;
    EXPECT_DOUBLE_EQ(metric(r, "sink.count"), 25);  // all reached the sink after held's finish()
    EXPECT_DOUBLE_EQ(metric(r, "sink.sum"), 300);
    EXPECT_DOUBLE_EQ(metric(r, "held.items"), 25);
    EXPECT_EQ(values(r, "held.sum"), std::vector<double>{300});
  }
}

TEST(Runner, ZipStopsAtShorterStreamAndCountsDropped) {
  const char* yaml = R"(mspipe: 1
nodes:
  a: {type: test.counter, params: {count: 10}}
  b: {type: test.counter, params: {count: 4}}
  sum: {type: test.add}
edges:
  - a.out -> sum.a
  - b.out -> sum.b
)";
  for (bool sequential : {true, false}) {
    const RunResult r = run(yaml, sequential, "zip");
    ASSERT_EQ(r.status, RunResult::Status::kOk);
    EXPECT_EQ(values(r, "sum.out"), (std::vector<double>{0, 2, 4, 6}));
    EXPECT_DOUBLE_EQ(metric(r, "sum.items"), 4);
  }
}

TEST(Runner, ThrowingStageStopsRunAndNamesNode) {
  const char* yaml = R"(mspipe: 1
nodes:
  src: {type: test.counter, params: {count: 100000}}
  broken: {type: test.fail, params: {at: 5}}
  sink: {type: test.collect}
edges:
  - src.out -> broken.in
  - broken.out -> sink.in
)";
  for (bool sequential : {true, false}) {
    const RunResult r = run(yaml, sequential, "fail");
    EXPECT_EQ(r.status, RunResult::Status::kStageFailed);
    EXPECT_EQ(r.failed_node, "broken");
    EXPECT_NE(r.message.find("deliberate failure at item 5"), std::string::npos) << r.message;
    // The run stopped there: the source did not run to its end.
    EXPECT_LT(metric(r, "src.items"), 100000);
  }
}

TEST(Runner, DataAndConfigErrorsAreClassified) {
  const char* data = R"(mspipe: 1
nodes:
  src: {type: test.counter}
  bad: {type: test.fail, params: {at: 2, kind: data}}
edges:
  - src.out -> bad.in
)";
  const RunResult r = run(data, true, "dataerr");
  EXPECT_EQ(r.status, RunResult::Status::kDataError);
  EXPECT_NE(r.message.find("input.txt:7: expected 8 columns"), std::string::npos) << r.message;

  const char* config = R"(mspipe: 1
nodes:
  src: {type: test.counter}
  bad1: {type: test.fail, params: {in_configure: true, kind: config}}
  bad2: {type: test.fail, params: {in_configure: true, kind: config}}
edges:
  - src.out -> bad1.in
  - src.out -> bad2.in
)";
  const RunResult c = run(config, false, "configerr");
  EXPECT_EQ(c.status, RunResult::Status::kConfigError);
  // Both nodes' problems, before any data flowed.
  EXPECT_NE(c.message.find("node 'bad1'"), std::string::npos) << c.message;
  EXPECT_NE(c.message.find("node 'bad2'"), std::string::npos) << c.message;
  EXPECT_DOUBLE_EQ(metric(c, "src.items"), 0);
}

TEST(Runner, QualityGateFailsAfterCompleting) {
  const char* yaml = R"(mspipe: 1
nodes:
  src: {type: test.counter, params: {count: 10}}
  sink: {type: test.collect, params: {gate_max_sum: 10}}
edges:
  - src.out -> sink.in
)";
  const RunResult r = run(yaml, true, "gate");
  EXPECT_EQ(r.status, RunResult::Status::kQualityGateFailed);
  EXPECT_DOUBLE_EQ(metric(r, "sink.count"), 10);
  EXPECT_NE(r.message.find("sink: sum above gate_max_sum"), std::string::npos);
}

TEST(Runner, StopRequestEndsStreamsAndFlushes) {
  const char* yaml = R"(mspipe: 1
nodes:
  src: {type: test.counter, params: {count: 1000000, sleep_us: 100}}
  held: {type: test.buffer_until_end}
edges:
  - src.out -> held.in
)";
  for (bool sequential : {true, false}) {
    std::atomic<bool> stop{false};
    std::thread stopper([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      stop = true;
    });
    const RunResult r = run(yaml, sequential, "stop", 16, &stop);
    stopper.join();
    EXPECT_EQ(r.status, RunResult::Status::kInterrupted);
    const double n = metric(r, "src.items");
    EXPECT_GT(n, 0);
    EXPECT_LT(n, 1000000);
    // Everything emitted before the stop went through and was flushed at finish.
    EXPECT_EQ(values(r, "held.out").size(), static_cast<std::size_t>(n));
  }
}

// Issue 24: a stop at start-up made eval.trajectory's finish throw "no
// estimate" (ConfigError): the run ended config_error, exit 78, not interrupted.
TEST(Runner, AFailureAfterTheStopIsTheInterruptsConsequenceNotTheOutcome) {
  const char* yaml = R"(mspipe: 1
nodes:
  src: {type: test.counter, params: {count: 1000}}
  sink: {type: test.collect, params: {min_count: 1}}
edges:
  - src.out -> sink.in
)";
  for (bool sequential : {true, false}) {
    const std::atomic<bool> stop{true};  // interrupted before the first item
    const RunResult r = run(yaml, sequential, "stop-at-start", 16, &stop);
    EXPECT_EQ(r.status, RunResult::Status::kInterrupted) << r.message;
    EXPECT_NE(r.message.find("after the interrupt, node 'sink': "), std::string::npos) << r.message;
    EXPECT_EQ(metric(r, "src.items"), 0);
    // Not interrupted, the same failure is the outcome.
    const char* empty =
        "mspipe: 1\nnodes:\n  src: {type: test.counter, params: {count: 0}}\n"
        "  sink: {type: test.collect, params: {min_count: 1}}\nedges:\n  - src.out -> sink.in\n";
    EXPECT_EQ(run(empty, sequential, "empty").status, RunResult::Status::kConfigError);
  }
}

TEST(Runner, MetricsHaveTimingsForEveryNode) {
  const RunResult r = run(kDiamond, true, "metrics");
  for (const char* node : {"src", "off", "slow", "fast", "sum", "shifted", "held", "late", "sink"}) {
    EXPECT_FALSE(std::isnan(metric(r, std::string(node) + ".time_ms_median"))) << node;
    EXPECT_FALSE(std::isnan(metric(r, std::string(node) + ".time_ms_p95"))) << node;
  }
  EXPECT_DOUBLE_EQ(metric(r, "run.frames"), 500);
  EXPECT_GT(metric(r, "run.wall_s"), 0);
  const std::string json = metrics_json(r.metrics);
  EXPECT_EQ(json.front(), '{');
  EXPECT_NE(json.find("\"run.status\": \"ok\""), std::string::npos);
  EXPECT_NE(json.find("\"sink.count\": 500"), std::string::npos) << json;
}

TEST(Runner, DroppedItemsCountedTheSameInBothModes) {
  const char* yaml = R"(mspipe: 1
nodes:
  a: {type: test.counter, params: {count: 3}}
  b: {type: test.counter, params: {count: 10}}
  sum: {type: test.add}
edges:
  - a.out -> sum.a
  - b.out -> sum.b
)";
  for (bool sequential : {true, false}) {
    const RunResult r = run(yaml, sequential, "dropped");
    EXPECT_DOUBLE_EQ(metric(r, "sum.dropped_items"), 7) << (sequential ? "sequential" : "parallel");
  }
}
