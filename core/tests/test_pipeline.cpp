#include <gtest/gtest.h>

#include <unistd.h>
#include <fstream>

#include <sstream>

#include "mspipe/runtime/yaml_checks.hpp"
#include "test_support.hpp"

using namespace mspipe;
using mspipe::testing::parse;

namespace {

// The one diagnostic expected, with its exact position and a part of its message.
void expect_single_error(const std::string& yaml, int line, int column, const std::string& part,
                         const PipelineOverrides& overrides = {}) {
  auto p = parse(yaml, overrides);
  ASSERT_EQ(p.diags.error_count(), 1u) << p.text();
  const Diagnostic d = p.diags.sorted().front();
  EXPECT_EQ(d.location.line, line) << p.text();
  EXPECT_EQ(d.location.column, column) << p.text();
  EXPECT_NE(d.message.find(part), std::string::npos) << p.text();
}

const char* kGood = R"(mspipe: 1
description: two counters zipped
args:
  n: {default: 5, help: items}
nodes:
  a: {type: test.counter, params: {count: "${n}"}}
  b: {type: test.counter, params: {count: "${n}", scale: 10}}
  sum: {type: test.add}
  sink: {type: test.collect}
edges:
  - a.out -> sum.a
  - b.out -> sum.b
  - sum.out -> sink.in
)";

}  // namespace

TEST(Pipeline, ValidFileParses) {
  auto p = parse(kGood);
  ASSERT_FALSE(p.diags.has_errors()) << p.text();
  EXPECT_EQ(p.pipeline.nodes.size(), 4u);
  EXPECT_EQ(p.pipeline.edges.size(), 3u);
  EXPECT_EQ(p.pipeline.nodes[0].params.integer("count"), 5);
  EXPECT_DOUBLE_EQ(p.pipeline.nodes[1].params.real("scale"), 10.0);
  EXPECT_EQ(p.pipeline.name, "test");
  // Sources before their consumers.
  const auto& order = p.pipeline.topological_order;
  auto pos = [&](int node) { return std::find(order.begin(), order.end(), node) - order.begin(); };
  EXPECT_LT(pos(0), pos(2));
  EXPECT_LT(pos(2), pos(3));
}

TEST(Pipeline, SetOverridesArgument) {
  PipelineOverrides o;
  o.set["n"] = "42";
  auto p = parse(kGood, o);
  ASSERT_FALSE(p.diags.has_errors()) << p.text();
  EXPECT_EQ(p.pipeline.nodes[0].params.integer("count"), 42);
  EXPECT_TRUE(p.pipeline.args[0].overridden);
}

TEST(Pipeline, SetOfUnknownArgumentSuggests) {
  PipelineOverrides o;
  o.set["nn"] = "3";
  auto p = parse(kGood, o);
  ASSERT_EQ(p.diags.error_count(), 1u) << p.text();
  EXPECT_NE(p.text().find("no argument 'nn' (did you mean 'n'?)"), std::string::npos) << p.text();
}

TEST(PipelineErrors, YamlSyntax) {
  expect_single_error("mspipe: 1\nnodes:\n  a: {type: test.counter\n", 4, 1, "YAML syntax");
}

TEST(PipelineErrors, MissingVersion) {
  expect_single_error("nodes:\n  a: {type: test.counter}\n", 1, 1, "missing 'mspipe: 1'");
}

TEST(PipelineErrors, WrongVersion) {
  expect_single_error("mspipe: 2\nnodes:\n  a: {type: test.counter}\n", 1, 9, "unsupported pipeline format version");
}

TEST(PipelineErrors, UnknownTopLevelKeySuggests) {
  expect_single_error("mspipe: 1\nnodes:\n  a: {type: test.counter}\nedgse: []\n", 4, 1,
                      "unknown top-level key 'edgse' (did you mean 'edges'?)");
}

TEST(PipelineErrors, DuplicateKeyAnywhere) {
  expect_single_error("mspipe: 1\nnodes:\n  a: {type: test.counter}\n  a: {type: test.counter}\n", 4, 3,
                      "duplicate key 'a' (first defined at line 3)");
  expect_single_error("mspipe: 1\nnodes:\n  a: {type: test.counter, params: {count: 1, count: 2}}\n", 3, 46,
                      "duplicate key 'count'");
}

TEST(PipelineErrors, UnknownStageTypeSuggests) {
  expect_single_error("mspipe: 1\nnodes:\n  a: {type: test.countr}\n", 3, 13,
                      "unknown stage type 'test.countr' (did you mean 'test.counter'?)");
  // Where plugins are looked for, so a user can tell a missing plugin from a misspelling.
  expect_single_error("mspipe: 1\nnodes:\n  a: {type: test.countr}\n", 3, 13, "MSPIPE_PLUGIN_PATH, colon-separated");
}

TEST(PipelineErrors, UnknownNodeKey) {
  expect_single_error("mspipe: 1\nnodes:\n  a: {type: test.counter, parms: {}}\n", 3, 27,
                      "unknown key of node 'a' 'parms' (did you mean 'params'?)");
}

// A wrong type names its node, and says which --set gave the value.
TEST(PipelineErrors, WrongTypeNamesTheNodeAndTheSet) {
  PipelineOverrides o;
  o.set["n"] = "abc";
  expect_single_error(
      "mspipe: 1\nargs:\n  n: {default: 3}\nnodes:\n  a: {type: test.counter, params: {count: \"${n}\"}}\n", 5, 43,
      "node 'a': parameter 'count' must be an integer, got 'abc' (from --set n=abc)", o);
}

TEST(PipelineErrors, UnknownParameterSuggests) {
  expect_single_error("mspipe: 1\nnodes:\n  a:\n    type: test.counter\n    params:\n      cuont: 3\n", 6, 7,
                      "stage test.counter has no parameter 'cuont' (did you mean 'count'?)");
}

TEST(PipelineErrors, WrongParameterType) {
  expect_single_error("mspipe: 1\nnodes:\n  a:\n    type: test.counter\n    params:\n      count: many\n", 6, 14,
                      "parameter 'count' must be an integer, got 'many'");
  expect_single_error("mspipe: 1\nnodes:\n  a:\n    type: test.counter\n    params:\n      count: [1, 2]\n", 6, 14,
                      "must be of type int, got a list");
}

TEST(PipelineErrors, OutOfRangeValueNamesBound) {
  const char* yaml =
      "mspipe: 1\nnodes:\n  p:\n    type: test.params\n    params:\n      dataset: /data\n      features: 50\n";
  expect_single_error(yaml, 7, 17, "node 'p': parameter 'features' = 50 is below the minimum 100");
}

TEST(PipelineErrors, NotAnAllowedValue) {
  const char* yaml = "mspipe: 1\nnodes:\n  p:\n    type: test.params\n    params: {dataset: /d, mode: rgb}\n";
  expect_single_error(yaml, 5, 33, "parameter 'mode' = rgb is not one of: monocular, stereo, rgbd");
}

TEST(PipelineErrors, ListElementConstraints) {
  const char* yaml =
      "mspipe: 1\nnodes:\n  p:\n    type: test.params\n    params: {dataset: /d, cameras: [cam0, cam2]}\n";
  expect_single_error(yaml, 5, 43, "parameter 'cameras' = cam2 is not one of: cam0, cam1");
}

TEST(PipelineErrors, MissingRequiredParameter) {
  expect_single_error("mspipe: 1\nnodes:\n  p: {type: test.params}\n", 3, 3,
                      "node 'p': missing required parameter 'dataset'");
}

TEST(PipelineErrors, UndefinedArgumentSuggests) {
  const char* yaml =
      "mspipe: 1\nargs:\n  count: {default: 3}\nnodes:\n  a: {type: test.counter, params: {count: \"${cuont}\"}}\n";
  expect_single_error(yaml, 5, 44, "undefined argument '${cuont}' (did you mean 'count'?)");
}

TEST(PipelineErrors, ArgumentWithoutDefaultNeedsSet) {
  const char* yaml = "mspipe: 1\nargs:\n  data: {help: folder}\nnodes:\n  a: {type: test.counter}\n";
  expect_single_error(yaml, 3, 3, "argument 'data' has no default");
  PipelineOverrides o;
  o.set["data"] = "/x";
  EXPECT_FALSE(parse(yaml, o).diags.has_errors());
}

TEST(PipelineErrors, MalformedEdge) {
  expect_single_error("mspipe: 1\nnodes:\n  a: {type: test.counter}\nedges:\n  - a.out => b.in\n", 5, 5,
                      "malformed edge 'a.out => b.in'");
}

TEST(PipelineErrors, UnknownNodeInEdgeSuggests) {
  const char* yaml =
      "mspipe: 1\nnodes:\n  source: {type: test.counter}\n  sink: {type: test.collect}\nedges:\n"
      "  - sorce.out -> sink.in\n";
  expect_single_error(yaml, 6, 5, "unknown node 'sorce' (did you mean 'source'?)");
}

TEST(PipelineErrors, UnknownPortSuggestsAndExplainsDirection) {
  const char* yaml =
      "mspipe: 1\nnodes:\n  source: {type: test.counter}\n  sink: {type: test.collect}\nedges:\n"
      "  - source.otu -> sink.in\n";
  expect_single_error(yaml, 6, 5, "has no output 'otu' (did you mean 'out'?)");
  const char* reversed =
      "mspipe: 1\nnodes:\n  a: {type: test.counter}\n  s: {type: test.add}\n  c: {type: test.collect}\nedges:\n"
      "  - a.out -> s.a\n  - a.out -> s.b\n  - s.a -> c.in\n";
  expect_single_error(reversed, 9, 5, "('a' is an input of s)");
}

TEST(PipelineErrors, TypeMismatchBetweenPorts) {
  const char* yaml =
      "mspipe: 1\nnodes:\n  source: {type: test.counter}\n  poses: {type: test.pose_sink}\nedges:\n"
      "  - source.out -> poses.poses\n";
  expect_single_error(yaml, 6, 5,
                      "type mismatch: source.out produces mspipe.Scalar but poses.poses takes mspipe.CameraPose");
}

TEST(PipelineErrors, TypeMismatchThroughPassThrough) {
  // jitter.out takes the type of what feeds jitter.in (Scalar), so feeding poses is wrong.
  const char* yaml =
      "mspipe: 1\nnodes:\n  source: {type: test.counter}\n  j: {type: test.jitter}\n  poses: {type: test.pose_sink}\n"
      "edges:\n  - source.out -> j.in\n  - j.out -> poses.poses\n";
  expect_single_error(yaml, 8, 5, "j.out produces mspipe.Scalar but poses.poses takes mspipe.CameraPose");
}

TEST(PipelineErrors, UnconnectedRequiredInput) {
  expect_single_error("mspipe: 1\nnodes:\n  a: {type: test.counter}\n  s: {type: test.add}\nedges:\n  - a.out -> s.a\n",
                      4, 3, "node 's': required input 'b' (mspipe.Scalar) is not connected");
}

TEST(PipelineErrors, InputFedTwice) {
  const char* yaml =
      "mspipe: 1\nnodes:\n  a: {type: test.counter}\n  b: {type: test.counter}\n  c: {type: test.collect}\n"
      "edges:\n  - a.out -> c.in\n  - b.out -> c.in\n";
  expect_single_error(yaml, 8, 5, "input c.in is already fed by a.out (line 7)");
}

TEST(PipelineErrors, Cycle) {
  const char* yaml =
      "mspipe: 1\nnodes:\n  a: {type: test.counter}\n  s: {type: test.add}\n  j: {type: test.jitter}\nedges:\n"
      "  - a.out -> s.a\n  - s.out -> j.in\n  - j.out -> s.b\n";
  expect_single_error(yaml, 8, 5, "the edges form a cycle: s -> j -> s");
}

TEST(PipelineErrors, AllProblemsInOnePass) {
  const char* yaml = R"(mspipe: 1
nodes:
  source: {type: test.countr}
  sink: {type: test.collect, params: {fille: x}}
  p: {type: test.params, params: {dataset: /d, ratio: 1.5}}
edges:
  - sorce.out -> sink.in
)";
  auto p = parse(yaml);
  const auto d = p.diags.sorted();
  ASSERT_EQ(d.size(), 4u) << p.text();
  EXPECT_EQ(format_diagnostic(d[0]),
            "/pipelines/test.yaml:3:18: error: unknown stage type 'test.countr' (did you mean 'test.counter'?) (see "
            "`mspipe plugins`; plugins are searched in the build's plugin folder, then in each folder of "
            "MSPIPE_PLUGIN_PATH, colon-separated)");
  EXPECT_EQ(d[1].location.line, 4);
  EXPECT_EQ(d[1].location.column, 39);
  EXPECT_EQ(d[2].location.line, 5);
  EXPECT_EQ(d[2].location.column, 55);
  EXPECT_EQ(d[3].location.line, 7);
  EXPECT_EQ(d[3].location.column, 5);
}

TEST(Pipeline, RelativePathsResolveAgainstFileOrWorkingFolder) {
  const char* yaml =
      "mspipe: 1\nargs:\n  data: {default: ../data}\nnodes:\n  p: {type: test.params, params: {dataset: "
      "\"${data}/seq\"}}\n";
  auto p = parse(yaml);
  ASSERT_FALSE(p.diags.has_errors()) << p.text();
  EXPECT_EQ(p.pipeline.nodes[0].params.path("dataset"), "/data/seq");
  EXPECT_EQ(p.pipeline.nodes[0].params.path("output"), "/pipelines/out/result.txt");  // default, resolved too
  PipelineOverrides o;
  o.set["data"] = "mine";
  o.working_dir = "/home/user";
  auto q = parse(yaml, o);
  ASSERT_FALSE(q.diags.has_errors()) << q.text();
  EXPECT_EQ(q.pipeline.nodes[0].params.path("dataset"), "/home/user/mine/seq");
}

TEST(Pipeline, ListArgumentsSubstitute) {
  const char* yaml =
      "mspipe: 1\nargs:\n  cams: {default: \"[cam0, cam1]\"}\nnodes:\n"
      "  p: {type: test.params, params: {dataset: /d, cameras: \"${cams}\", origin: [1, 2.5, 3]}}\n";
  auto p = parse(yaml);
  ASSERT_FALSE(p.diags.has_errors()) << p.text();
  EXPECT_EQ(p.pipeline.nodes[0].params.texts("cameras"), (std::vector<std::string>{"cam0", "cam1"}));
  EXPECT_EQ(p.pipeline.nodes[0].params.reals("origin"), (std::vector<double>{1, 2.5, 3}));
}

TEST(Pipeline, ResolvedYamlIsItselfAValidPipelineWithDefaults) {
  PipelineOverrides o;
  o.set["n"] = "7";
  auto p = parse(kGood, o);
  ASSERT_FALSE(p.diags.has_errors());
  const std::string resolved = resolved_yaml(p.pipeline);
  EXPECT_NE(resolved.find("count: 7"), std::string::npos) << resolved;
  EXPECT_NE(resolved.find("sleep_us: 0"), std::string::npos) << resolved;  // defaults filled in
  auto again = parse(resolved);
  ASSERT_FALSE(again.diags.has_errors()) << again.text() << resolved;
  EXPECT_EQ(again.pipeline.nodes[0].params.integer("count"), 7);
  EXPECT_EQ(resolved_yaml(again.pipeline), resolved);
}

TEST(Pipeline, GraphOutputs) {
  auto p = parse(kGood);
  const std::string dot = graph_dot(p.pipeline);
  EXPECT_NE(dot.find("\"a\" -> \"sum\""), std::string::npos) << dot;
  const std::string text = graph_text(p.pipeline);
  EXPECT_NE(text.find("sum.out -> sink.in  (mspipe.Scalar)"), std::string::npos) << text;
}

TEST(Suggestions, ClosestMatch) {
  EXPECT_EQ(closest_match("sorce", {"source", "sink"}), "source");
  EXPECT_EQ(closest_match("xyz", {"source", "sink"}), "");
  EXPECT_EQ(closest_match("Source", {"source"}), "source");
}

TEST(PipelineErrors, SelfReferencingAliasIsAnErrorNotACrash) {
  auto p = parse("mspipe: 1\nnodes: &n {a: *n}\n");
  ASSERT_EQ(p.diags.error_count(), 1u) << p.text();
  EXPECT_NE(p.text().find("alias refers to a node that contains it"), std::string::npos) << p.text();
  auto q = parse("mspipe: 1\n? [a, b]\n: 1\nnodes: {}\n");
  EXPECT_NE(q.text().find("map keys must be plain names"), std::string::npos) << q.text();
}

TEST(PipelineErrors, SecondYamlDocument) {
  expect_single_error("mspipe: 1\nnodes:\n  a: {type: test.counter}\n---\nedges: []\n", 5, 1,
                      "a pipeline file holds one YAML document");
}

TEST(PipelineErrors, NonTextDescription) {
  expect_single_error("mspipe: 1\ndescription: [a, b]\nnodes:\n  a: {type: test.counter}\n", 2, 14,
                      "'description' must be text");
}

TEST(Pipeline, ArgumentDefaultsUseEarlierArguments) {
  const char* yaml =
      "mspipe: 1\nargs:\n  root: {default: /data}\n  seq: {default: \"${root}/v1\"}\nnodes:\n"
      "  p: {type: test.params, params: {dataset: \"${seq}\"}}\n";
  auto p = parse(yaml);
  ASSERT_FALSE(p.diags.has_errors()) << p.text();
  EXPECT_EQ(p.pipeline.nodes[0].params.path("dataset"), "/data/v1");
  // A later argument is not visible (no loops possible), and the message says so rather than "undefined".
  expect_single_error(
      "mspipe: 1\nargs:\n  a: {default: \"${b}\"}\n  b: {default: x}\nnodes:\n  n: {type: test.counter}\n", 3, 17,
      "argument 'b' is not declared above this default (it is on line 4)");
}

TEST(PipelineErrors, CycleFoundFromDownstreamNode) {
  // The first node in the file is downstream of the cycle: the report still names it with a position.
  const char* yaml =
      "mspipe: 1\nnodes:\n  sink: {type: test.collect}\n  src: {type: test.counter}\n  s: {type: test.add}\n"
      "  j: {type: test.jitter}\nedges:\n  - src.out -> s.a\n  - s.out -> j.in\n  - j.out -> s.b\n  - j.out -> "
      "sink.in\n";
  expect_single_error(yaml, 9, 5, "the edges form a cycle: s -> j -> s");
}

TEST(PipelineErrors, BlockScalarSubstitutionPointsAtScalar) {
  expect_single_error(
      "mspipe: 1\nnodes:\n  a:\n    type: test.params\n    params:\n      dataset: >-\n        ${nope}\n", 6, 16,
      "undefined argument '${nope}'");
}

// Issue 24: validation is linear in the nodes (its speed: bench/pipeline_validation.cpp).
// The rewritten topological sort keeps its order (file order among ready nodes)
// and its cycle report on a graph too big for the old quadratic one to matter.
TEST(Pipeline, LargeGraphKeepsFileOrderAmongReadyNodesAndFindsItsCycle) {
  const int n = 3000;
  std::ostringstream y;
  y << "mspipe: 1\nnodes:\n  sink: {type: test.collect}\n";
  for (int k = n - 1; k >= 0; --k) y << "  s" << k << ": {type: test.add}\n";
  y << "  a: {type: test.counter}\n  b: {type: test.counter}\nedges:\n  - s" << n - 1 << ".out -> sink.in\n";
  for (int k = n - 1; k >= 1; --k) y << "  - s" << k - 1 << ".out -> s" << k << ".a\n  - b.out -> s" << k << ".b\n";
  y << "  - a.out -> s0.a\n  - b.out -> s0.b\n";
  auto p = parse(y.str());
  ASSERT_FALSE(p.diags.has_errors()) << p.text().substr(0, 2000);
  const auto& order = p.pipeline.topological_order;
  ASSERT_EQ(order.size(), p.pipeline.nodes.size());
  // a and b are the only ready nodes, a first (file order), then the chain s0..s(n-1), then the sink.
  EXPECT_EQ(p.pipeline.nodes[order[0]].name, "a");
  EXPECT_EQ(p.pipeline.nodes[order[1]].name, "b");
  for (int k = 0; k < n; ++k) ASSERT_EQ(p.pipeline.nodes[order[2 + k]].name, "s" + std::to_string(k));
  EXPECT_EQ(p.pipeline.nodes[order.back()].name, "sink");

  // Close the chain into a cycle: reported once, as the cycle through its first edge in the file.
  std::string text = y.str();
  text.replace(text.find("  - a.out -> s0.a\n"), 18, "  - s" + std::to_string(n - 1) + ".out -> s0.a\n");
  auto c = parse(text);
  ASSERT_EQ(c.diags.error_count(), 1u) << c.text().substr(0, 2000);
  EXPECT_NE(c.text().find("the edges form a cycle: s" + std::to_string(n - 2) + " -> s" + std::to_string(n - 1) +
                          " -> s0 -> s1"),
            std::string::npos)
      << c.text().substr(0, 300);
}

TEST(Pipeline, AliasesAreWalkedOnceAndSelfContainingOnesRefused) {
  auto p = parse(
      "mspipe: 1\nnodes:\n  a: {type: test.counter, params: &c {count: 3}}\n  b: {type: test.counter, params: *c}\n"
      "  s: {type: test.add}\n  k: {type: test.collect}\nedges:\n  - a.out -> s.a\n  - b.out -> s.b\n"
      "  - s.out -> k.in\n");
  EXPECT_FALSE(p.diags.has_errors()) << p.text();
  auto q = parse("mspipe: 1\nnodes: &n\n  a: *n\nedges: []\n");
  EXPECT_NE(q.text().find("a YAML alias refers to a node that contains it"), std::string::npos) << q.text();
}

// Issue 24: yaml-cpp's messages for these were "end of map not found", "bad
// file" (or a stack overflow) and the file's raw bytes.
TEST(PipelineErrors, TabInIndentationSaysSo) {
  expect_single_error("mspipe: 1\nnodes:\n\ta: {type: test.counter}\nedges: []\n", 3, 1,
                      "a tab in the indentation: YAML indents with spaces only");
  // A tab inside a value is text, not indentation.
  EXPECT_FALSE(parse("mspipe: 1\ndescription: \"a\tb\"\nnodes:\n  a: {type: test.counter}\n  k: {type: "
                     "test.collect}\nedges:\n  - a.out -> k.in\n")
                   .diags.has_errors());
}

// Issue 24: an artifact name outside --out passed `mspipe validate` and failed
// only once the run had started; artifact parameters are checked with the pipeline.
TEST(PipelineErrors, AnArtifactOutsideTheOutputFolderIsAPipelineError) {
  const std::string head = "mspipe: 1\nnodes:\n  a: {type: test.counter}\n  k: {type: test.collect, params: {file: ";
  const std::string tail = "}}\nedges:\n  - a.out -> k.in\n";
  for (const std::string bad : {"../../x.csv", "/tmp/x.csv", "sub/../../x.csv"})
    expect_single_error(head + bad + tail, 4, 42,
                        "parameter 'file' = " + bad +
                            " is not inside the run's output folder (--out): give a relative name without '..'");
  for (const std::string good : {"x.csv", "sub/x.csv", "sub/../x.csv", "''"})
    EXPECT_FALSE(parse(head + good + tail).diags.has_errors()) << good;
  // From --set, named as such.
  PipelineOverrides o;
  o.set["f"] = "../y.csv";
  auto p = parse(
      "mspipe: 1\nargs:\n  f: {default: x.csv}\nnodes:\n  a: {type: test.counter}\n"
      "  k: {type: test.collect, params: {file: \"${f}\"}}\nedges:\n  - a.out -> k.in\n",
      o);
  EXPECT_NE(p.text().find("is not inside the run's output folder"), std::string::npos) << p.text();
}

// Found by fuzzing: these made yaml-cpp 0.7 loop for ever, allocating without
// bound (the 6-byte file ",edges"). Refused before yaml-cpp sees them.
TEST(PipelineErrors, TextsThatHangYamlCppAreRefusedFirst) {
  const std::vector<std::pair<std::string, SourceLocation>> hangs = {
      {",edges", {1, 1}},
      {"  ,a", {1, 3}},
      {"\n\n,x", {3, 1}},
      {"#c\n,x", {2, 1}},
      {"--- ,x", {1, 5}},
      {"---\n,x", {2, 1}},
      {"\"a\",b", {1, 4}},
      {"&x ,y", {1, 4}},
      {"!t ,y", {1, 4}},
      {"'a' , b", {1, 5}},
      {"\"\"\"x\"\"\",e", {1, 8}},
      {"\"a\" 'b' \"c\",d", {1, 12}},
      {"mspipe: 1\n...\n,x", {3, 1}},
      // after a whole top-level value (a CI fuzz run's timeout)
      {"- a\n,", {2, 1}},
      {"[a]\n,", {2, 1}},
      {"{a: 1} ,b", {1, 8}},
      {"mspipe: 1\n---\n- a\n  - b\n, c", {5, 1}}};
  for (const auto& [text, where] : hangs) {
    const SourceLocation at = yaml_parser_hang_at(text);
    EXPECT_EQ(at.line, where.line) << text;
    EXPECT_EQ(at.column, where.column) << text;
    expect_single_error(text, where.line, where.column, "a ',' here is not YAML");
  }
  // A root that is a quoted text, then anything: yaml-cpp looped on such files too (found by fuzzing).
  for (const auto& [text, where] : std::vector<std::pair<std::string, SourceLocation>>{
           {"\"\"\"\"x\"\"\nargs:\n  - a.b -> c, d\n", {1, 1}}, {"# c\n  'a' b", {2, 3}}, {"---\n\"a\"\n", {2, 1}}}) {
    const SourceLocation at = yaml_quoted_root_at(text);
    EXPECT_EQ(at.line, where.line) << text;
    EXPECT_EQ(at.column, where.column) << text;
    expect_single_error(text, where.line, where.column, "the top level is a quoted text, not keys and values");
  }
  for (const std::string key : {"\"mspipe\": 1", "'a' : b", "mspipe: 1\n\"x\": y", "a, b", "[\"a\", b]"})
    EXPECT_EQ(yaml_quoted_root_at(key).line, 0) << key;
  // Commas where YAML has them are left to yaml-cpp.
  for (const std::string ok :
       {"mspipe: 1\n,a", "a, b", "a: [b, c]", "- ,a", "a: b ,c", "[a, b]", "{a: 1, b: 2}", "\"a, b\": c", "a: |\n ,x"})
    EXPECT_EQ(yaml_parser_hang_at(ok).line, 0) << ok;
  // A list value from --set goes through yaml-cpp too.
  PipelineOverrides o;
  o.set["l"] = ",x";
  auto p = parse(
      "mspipe: 1\nargs:\n  l: {default: \"[]\"}\nnodes:\n  a: {type: test.counter}\n"
      "  p: {type: test.params, params: {dataset: /d, cameras: \"${l}\"}}\nedges:\n  - a.out -> p.in\n",
      o);
  EXPECT_NE(p.text().find("must be a list"), std::string::npos) << p.text();
}

// Issue 24: an unreadable pipeline file was reported without the reason.
TEST(PipelineErrors, AnUnreadablePipelineFileSaysWhy) {
  const std::filesystem::path dir = mspipe::testing::temp_dir("unreadable-pipeline");
  Diagnostics diags;
  load_pipeline(dir, {}, mspipe::testing::test_registry(), diags);  // a folder
  ASSERT_TRUE(diags.has_errors());
  EXPECT_NE(format_diagnostic(diags.sorted().front()).find("cannot read the pipeline file: Is a directory"),
            std::string::npos)
      << format_diagnostic(diags.sorted().front());
  Diagnostics missing;
  load_pipeline(dir / "none.yaml", {}, mspipe::testing::test_registry(), missing);
  ASSERT_TRUE(missing.has_errors());
  EXPECT_NE(
      format_diagnostic(missing.sorted().front()).find("cannot read the pipeline file: No such file or directory"),
      std::string::npos);
  if (::geteuid() != 0) {  // root reads a file of mode 000
    const auto file = dir / "p.yaml";
    std::ofstream(file) << "mspipe: 1\n";
    std::filesystem::permissions(file, std::filesystem::perms::none);
    Diagnostics denied;
    load_pipeline(file, {}, mspipe::testing::test_registry(), denied);
    ASSERT_TRUE(denied.has_errors());
    EXPECT_NE(format_diagnostic(denied.sorted().front()).find("Permission denied"), std::string::npos);
  }
}

TEST(PipelineErrors, DeepNestingIsRefusedWithItsPosition) {
  // "nodes: " is 7 columns: the 65th bracket is at column 72.
  const std::string deep = "mspipe: 1\nnodes: " + std::string(5000, '[') + std::string(5000, ']') + "\n";
  expect_single_error(deep, 2, 7 + 65, "nested deeper than 64 levels");
}

TEST(PipelineErrors, BinaryBytesAreNamedNotEchoed) {
  auto p = parse(std::string("mspipe: 1\nnodes:\n  a\x01\x02\xff: {type: test.counter}\nedges: []\n"));
  ASSERT_EQ(p.diags.error_count(), 1u) << p.text();
  EXPECT_NE(p.text().find(":3:4: error: control byte 0x01 in the file"), std::string::npos) << p.text();
  EXPECT_EQ(p.text().find('\x01'), std::string::npos);
  auto q = parse(std::string("mspipe: 1\ndescription: caf\xe9\nnodes: {}\n"));  // Latin-1, not UTF-8
  EXPECT_NE(q.text().find(":2:17: error: the file is not UTF-8 text"), std::string::npos) << q.text();
  EXPECT_FALSE(parse("mspipe: 1\ndescription: caf\xc3\xa9\nnodes:\n  a: {type: test.counter}\n  k: {type: "
                     "test.collect}\nedges:\n  - a.out -> k.in\n")
                   .diags.has_errors());
}
