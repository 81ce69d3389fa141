// The util stages through the stage harness (mspipe/testing/stage_harness.hpp):
// the signal source, statistics with its quality gate, the CSV artifact.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "mspipe/payloads/scalar.hpp"
#include "mspipe/plugin.hpp"
#include "mspipe/runtime/registry.hpp"
#include "mspipe/testing/stage_harness.hpp"

namespace mspipe::util {
namespace {

using testing::StageHarness;

// The util stages compiled into this test, registered in-process.
const Registry& util_stages() {
  static Registry* r = [] {
    auto* registry = new Registry;
    for (const auto& s : detail::plugin_stage_list()) registry->add(s.spec, s.factory, "(util stages)");
    return registry;
  }();
  return *r;
}

TEST(UtilStages, ARampIsStampedAtTheRateAndItsStatisticsAreExact) {
  auto source = StageHarness::from(util_stages(), "util.signal");
  source.set("kind", std::string("ramp")).set("count", std::int64_t{5}).set("rate_hz", 10.0);
  source.run_source();
  const auto samples = source.outputs<Scalar>("samples");
  ASSERT_EQ(samples.size(), 5u);
  EXPECT_EQ(source.expected_items(), 5u);
  EXPECT_DOUBLE_EQ(source.packets("samples")[4].timestamp, 0.4);

  auto stats = StageHarness::from(util_stages(), "util.statistics");
  stats.set("fail_above", 100.0);
  for (const Packet& p : source.packets("samples")) stats.push_packets({{"in", p}});
  stats.finish();
  double mean = 0;
  for (const auto& s : samples) mean += s->value / 5.0;
  EXPECT_EQ(stats.metric("count"), 5.0);
  EXPECT_DOUBLE_EQ(*stats.metric("mean"), mean);
  EXPECT_DOUBLE_EQ(*stats.metric("min"), samples.front()->value);
  EXPECT_DOUBLE_EQ(*stats.metric("max"), samples.back()->value);
  EXPECT_TRUE(stats.failed_gates().empty());
}

TEST(UtilStages, AMeanAboveTheGateFailsIt) {
  auto stats = StageHarness::from(util_stages(), "util.statistics");
  stats.set("fail_above", 1.0);
  for (double v : {1.0, 2.0, 3.0}) stats.push("in", Scalar{v});
  stats.finish();
  ASSERT_EQ(stats.failed_gates().size(), 1u);
  EXPECT_NE(stats.failed_gates()[0].find("is above fail_above"), std::string::npos) << stats.failed_gates()[0];
}

TEST(UtilStages, WriteCsvWritesEveryItemAndRefusesANameOutsideTheRun) {
  auto csv = StageHarness::from(util_stages(), "util.write_csv");
  csv.set("file", std::string("out.csv"));
  csv.push("in", Scalar{1.5}, 0.25);
  csv.push("in", Scalar{-2.0}, 0.5);
  csv.finish();
  std::ifstream in(csv.artifact("out.csv"));
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("0.25"), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("-2"), std::string::npos) << text.str();
  auto outside = StageHarness::from(util_stages(), "util.write_csv");
  outside.set("file", std::string("../escape.csv"));
  EXPECT_THROW(outside.configure(), ConfigError);
}

}  // namespace
}  // namespace mspipe::util
