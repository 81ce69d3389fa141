// The `mspipe` command line as users and CI see it: exit codes, messages,
// run outputs (docs/contract.md).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>
#include "run_command.hpp"
#include "scratch_dir.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path kPlugins = MSPIPE_TEST_PLUGIN_ROOT;

using Result = mspipe::testing::CommandResult;
using mspipe::testing::shell_quote;

// Runs mspipe with the test plugins on the path (unless `plugin_path` says otherwise).
Result run_mspipe(const std::string& args, const std::string& plugin_path = (kPlugins / "testing").string()) {
  return mspipe::testing::run_command("MSPIPE_PLUGIN_PATH=" + shell_quote(plugin_path) + " " + shell_quote(MSPIPE_BIN) +
                                      " " + args + " 2>&1");
}

fs::path temp_dir(const std::string& name) { return mspipe::testing::scratch_dir("cli-" + name); }

fs::path write(const fs::path& file, const std::string& text) {
  std::ofstream(file) << text;
  return file;
}

std::string read(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

// Starts mspipe in the background (for signal tests).
pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setenv("MSPIPE_PLUGIN_PATH", (kPlugins / "testing").c_str(), 1);
    FILE* f = std::fopen(log.c_str(), "w");
    ::dup2(fileno(f), 1);
    ::dup2(fileno(f), 2);
    std::vector<char*> argv{const_cast<char*>(MSPIPE_BIN)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(MSPIPE_BIN, argv.data());
    ::_exit(127);
  }
  return pid;
}

bool wait_for(const std::function<bool()>& condition, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

bool has_partial_file(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (contains(e.path().filename().string(), ".partial-")) return true;
  return false;
}

int wait_exit(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// The synthetic scene into slam.orb: `scene` inside the scene's params braces, `slam` the lines of
// slam.orb's params (indented by six); slam.orb's params start at line 7.
std::string scene_into_slam(const std::string& scene, const std::string& slam) {
  return "mspipe: 1\nnodes:\n  scene: {type: sensors.synthetic_endoscope, params: {" + scene +
         "}}\n  slam:\n    type: slam.orb\n    params:\n" + slam + "edges:\n  - scene.frames -> slam.frames\n";
}

}  // namespace

TEST(Cli, ValidateReportsThreeMistakesWithPositionsAndExits78) {
  const fs::path dir = temp_dir("validate");
  const fs::path file = write(dir / "three.yaml", R"(mspipe: 1
nodes:
  source: {type: test.countr}
  sink:
    type: test.collect
    params: {file: out.txt, gate_max_sum: lots}
edges:
  - source.out -> snk.in
)");
  const Result r = run_mspipe("validate " + file.string());
  EXPECT_EQ(r.code, 78) << r.output;
  const std::string f = file.string();
  EXPECT_TRUE(contains(r.output, f + ":3:18: error: unknown stage type 'test.countr' (did you mean 'test.counter'?)"))
      << r.output;
  EXPECT_TRUE(
      contains(r.output, f + ":6:43: error: node 'sink': parameter 'gate_max_sum' must be a number, got 'lots'"))
      << r.output;
  EXPECT_TRUE(contains(r.output, f + ":8:5: error: edge refers to unknown node 'snk' (did you mean 'sink'?)"))
      << r.output;
  EXPECT_TRUE(contains(r.output, "3 errors")) << r.output;
}

TEST(Cli, ValidAndGraph) {
  const fs::path dir = temp_dir("graph");
  const fs::path file = write(dir / "ok.yaml",
                              "mspipe: 1\nnodes:\n  a: {type: test.counter}\n  b: {type: test.collect}\n"
                              "edges:\n  - a.out -> b.in\n");
  Result r = run_mspipe("validate " + file.string());
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "valid (2 nodes, 1 edges)")) << r.output;
  r = run_mspipe("graph " + file.string() + " --format dot");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "digraph \"ok\"")) << r.output;
  EXPECT_TRUE(contains(r.output, "\"a\" -> \"b\"")) << r.output;
  EXPECT_EQ(run_mspipe("graph " + file.string() + " --format svg").code, 2);
}

TEST(Cli, AbiMismatchIsRefusedNamingFileAndVersions) {
  const Result r = run_mspipe("plugins", (kPlugins / "abi_mismatch").string());
  EXPECT_EQ(r.code, 69) << r.output;
  EXPECT_TRUE(contains(r.output, (kPlugins / "abi_mismatch" / "mspipe_abi_probe.so").string())) << r.output;
  EXPECT_TRUE(contains(r.output, "ABI version 999")) << r.output;
  EXPECT_TRUE(contains(r.output, "core has ABI version 3")) << r.output;
}

TEST(Cli, DuplicateStageTypeNamesBothFiles) {
  const Result r = run_mspipe("plugins", (kPlugins / "duplicate").string());
  EXPECT_EQ(r.code, 69) << r.output;
  EXPECT_TRUE(contains(r.output, "stage type 'util.passthrough' is offered by two plugins")) << r.output;
  EXPECT_TRUE(contains(r.output, "mspipe_util.so")) << r.output;
  EXPECT_TRUE(contains(r.output, "mspipe_duplicate.so")) << r.output;
}

// Issue 24: bad plugin files are checked before dlopen (a truncated one died of
// SIGBUS inside it, a zero-byte one read "Bad file descriptor (another mspipe
// version?)"), and `plugins` lists the good ones while naming the bad.
fs::path bad_plugin_folder() {
  const fs::path dir = temp_dir("bad-plugins");
  fs::copy_file(kPlugins / "testing" / "mspipe_testing.so", dir / "mspipe_testing.so");
  const std::string elf = read(kPlugins / "testing" / "mspipe_testing.so");
  write(dir / "mspipe_cut.so", elf.substr(0, 4096));  // headers present, segments cut
  write(dir / "mspipe_empty.so", "");
  write(dir / "mspipe_text.so", "hello\n");
  return dir;
}

TEST(Cli, PluginsListsGoodPluginsAndNamesEachBadFile) {
  const fs::path dir = bad_plugin_folder();
  Result r = run_mspipe("plugins", dir.string());
  EXPECT_EQ(r.code, 69) << r.output;
  EXPECT_TRUE(contains(r.output, "test.slow_writer")) << r.output;  // the good plugin is listed
  EXPECT_TRUE(
      contains(r.output, (dir / "mspipe_cut.so").string() + ": truncated: 4096 bytes, but its loadable segments"))
      << r.output;
  EXPECT_TRUE(contains(r.output, (dir / "mspipe_empty.so").string() + ": the file is empty (0 bytes)")) << r.output;
  EXPECT_TRUE(contains(r.output,
                       (dir / "mspipe_text.so").string() + ": not an ELF shared object (it starts with 'hello\\x0a')"))
      << r.output;
  EXPECT_FALSE(contains(r.output, "Bad file descriptor")) << r.output;
  r = run_mspipe("plugins --json", dir.string());
  EXPECT_EQ(r.code, 69) << r.output;
  EXPECT_TRUE(contains(r.output, "\"errors\": [")) << r.output;
  EXPECT_TRUE(contains(r.output, "\"type\": \"test.slow_writer\"")) << r.output;
}

TEST(Cli, TruncatedPluginIsRefusedBeforeDlopenByEveryCommand) {
  const fs::path dir = temp_dir("cut-plugin");
  const std::string elf = read(kPlugins / "testing" / "mspipe_testing.so");
  write(dir / "mspipe_cut.so", elf.substr(0, elf.size() / 3));
  // The truncated file offers the test stages: a pipeline using them cannot run (69, not a signal).
  const fs::path pipeline = write(temp_dir("cut-plugin-run") / "p.yaml",
                                  "mspipe: 1\nnodes:\n  a: {type: test.counter, params: {count: 2}}\n"
                                  "  c: {type: test.collect}\nedges:\n  - a.out -> c.in\n");
  const std::string out = (temp_dir("cut-plugin-out") / "out").string();
  for (const std::string& command : {std::string("inspect test.counter"), "validate " + pipeline.string(),
                                     "graph " + pipeline.string(), "run " + pipeline.string() + " --out " + out}) {
    const Result r = run_mspipe(command, dir.string());
    EXPECT_EQ(r.code, 69) << command << ": " << r.output;
    EXPECT_TRUE(contains(r.output, (dir / "mspipe_cut.so").string() + ": truncated")) << command << ": " << r.output;
  }
}

// Issue 24: one bad file on MSPIPE_PLUGIN_PATH made every command fail with 69.
// It is skipped with a warning naming it; a pipeline that does not need it runs.
TEST(Cli, ABadPluginFileIsSkippedWhenThePipelineDoesNotNeedIt) {
  const fs::path dir = bad_plugin_folder();
  const fs::path pipeline = write(temp_dir("skip-bad-run") / "p.yaml",
                                  "mspipe: 1\nnodes:\n  a: {type: test.counter, params: {count: 2}}\n"
                                  "  c: {type: test.collect}\nedges:\n  - a.out -> c.in\n");
  const std::string out = (temp_dir("skip-bad-out") / "out").string();
  for (const std::string& command : {std::string("inspect test.counter"), "validate " + pipeline.string(),
                                     "graph " + pipeline.string(), "run " + pipeline.string() + " --out " + out}) {
    const Result r = run_mspipe(command, dir.string());
    EXPECT_EQ(r.code, 0) << command << ": " << r.output;
    EXPECT_TRUE(contains(r.output, "warning: skipped a plugin file: cannot load plugin " +
                                       (dir / "mspipe_cut.so").string() + ": truncated"))
        << command << ": " << r.output;
    EXPECT_TRUE(contains(r.output, (dir / "mspipe_empty.so").string() + ": the file is empty")) << r.output;
  }
  // A stage type nobody offers while files were skipped: the plugins (69), not a typo (78).
  const fs::path missing = write(temp_dir("skip-bad-missing") / "p.yaml",
                                 "mspipe: 1\nnodes:\n  a: {type: test.counter}\n  x: {type: vendor.thing}\n"
                                 "edges: []\n");
  const Result r = run_mspipe("validate " + missing.string(), dir.string());
  EXPECT_EQ(r.code, 69) << r.output;
  EXPECT_TRUE(contains(r.output,
                       "no loaded plugin offers stage type 'vendor.thing', and 3 plugin file(s) could not "
                       "be loaded"))
      << r.output;
  // Two plugins offering one stage type stay refused: which one runs would be a guess.
  const Result dup = run_mspipe("validate " + pipeline.string(), (kPlugins / "duplicate").string());
  EXPECT_EQ(dup.code, 69) << dup.output;
  EXPECT_TRUE(contains(dup.output, "is offered by two plugins")) << dup.output;
}

TEST(Cli, PluginsListsEveryStageType) {
  Result r = run_mspipe("plugins");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "util.signal")) << r.output;
  EXPECT_TRUE(contains(r.output, "test.slow_writer")) << r.output;
  r = run_mspipe("plugins --json");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "\"type\": \"util.passthrough\"")) << r.output;
  EXPECT_TRUE(contains(r.output, "\"abi\": 3")) << r.output;
}

TEST(Cli, InspectListsDeclaredParameters) {
  Result r = run_mspipe("inspect test.params");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "features (int) = 1000  [100, 20000]")) << r.output;
  EXPECT_TRUE(contains(r.output, "feature budget")) << r.output;
  EXPECT_TRUE(contains(r.output, "rate_hz (real) = 30  > 0  [Hz]")) << r.output;
  EXPECT_TRUE(contains(r.output, "mode (string) = monocular  one of: monocular, stereo, rgbd")) << r.output;
  EXPECT_TRUE(contains(r.output, "dataset (path) = (required)")) << r.output;
  EXPECT_TRUE(contains(r.output, "origin (real[]) = [0, 0, 0]  3 elements  [m]")) << r.output;
  r = run_mspipe("inspect test.params --json");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output,
                       "{\"name\": \"ratio\", \"type\": \"real\", \"default\": \"0.45\", \"required\": false, "
                       "\"range\": \"[0, 1]\", \"unit\": \"\", \"help\": \"selection threshold\"}"))
      << r.output;
  r = run_mspipe("inspect test.paramz");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "did you mean 'test.params'?")) << r.output;
}

// The dynamic-feature filters a plugin registers are extensions of the main
// registry, introspectable as stages are and listed with their plugin.
TEST(Cli, InspectShowsFeatureFilters) {
  Result r = run_mspipe("plugins");
  ASSERT_EQ(r.code, 0) << r.output;
  const std::size_t slam = r.output.find("plugin slam ");
  ASSERT_NE(slam, std::string::npos) << r.output;
  for (const char* name : {"epipolar", "reprojection", "appearance", "semantic"}) {
    const std::size_t at = r.output.find(std::string("\n  ") + name + " ");
    EXPECT_NE(at, std::string::npos) << name << "\n" << r.output;
    EXPECT_GT(at, slam) << name;  // under the plugin that offers it
  }
  EXPECT_TRUE(contains(r.output, " feature filter: ")) << r.output;
  r = run_mspipe("inspect epipolar");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "feature filter, from ")) << r.output;
  EXPECT_TRUE(contains(r.output, "mspipe_slam.so")) << r.output;
  EXPECT_TRUE(contains(r.output,
                       "set in slam.orb as: filters: {epipolar: {PARAM: VALUE}}, or filter_params: "
                       "epipolar.PARAM=VALUE"))
      << r.output;
  EXPECT_TRUE(contains(r.output, "threshold_px (real) = 1  > 0  [px]")) << r.output;
  EXPECT_TRUE(contains(r.output, "full_search_every (int) = 10  >= 1")) << r.output;
  r = run_mspipe("inspect semantic --json");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "{\"kind\": \"feature_filter\", \"name\": \"semantic\"")) << r.output;
  EXPECT_TRUE(contains(r.output, "\"evidence\": \"semantic\", \"reads the previous frame\": \"no\"")) << r.output;
  r = run_mspipe("plugins --json");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "\"extensions\": [{\"kind\": \"feature_filter\", \"name\": \"epipolar\"")) << r.output;
  r = run_mspipe("inspect epipolr");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(contains(r.output, "did you mean 'epipolar'?")) << r.output;
}

// Issue 22: filter parameters are YAML, checked by `mspipe validate` at their line and column
// (a misspelled filter passed validation and failed at configure).
TEST(Cli, FeatureFiltersAndTheirParametersAreCheckedByValidate) {
  const fs::path dir = temp_dir("filters-validate");
  const std::string scene = "frames: 30, tof: false";
  const fs::path bad = write(dir / "bad.yaml", scene_into_slam(scene,
                                                               "      filters:\n"
                                                               "        epipolr: {}\n"
                                                               "        reprojection: {sigma_px: lots}\n"
                                                               "        semantic: {use_maks: true}\n"
                                                               "      filter_params: [appearance.gain=1]\n"));
  Result r = run_mspipe("validate " + bad.string());
  EXPECT_EQ(r.code, 78) << r.output;
  const std::string f = bad.string();
  EXPECT_TRUE(contains(r.output, f + ":8:9: error: node 'slam': filters: unknown feature filter 'epipolr' (did you "
                                     "mean 'epipolar'?)"))
      << r.output;
  EXPECT_TRUE(contains(
      r.output, f + ":9:34: error: node 'slam': filters: reprojection.sigma_px: parameter 'sigma_px' must be a number, "
                    "got 'lots'"))
      << r.output;
  EXPECT_TRUE(
      contains(r.output, f + ":10:20: error: node 'slam': filters: semantic.use_maks: feature filter 'semantic' "
                             "has no parameter 'use_maks' (did you mean 'use_mask'?)"))
      << r.output;
  EXPECT_TRUE(contains(r.output, f + ":11:23: error: node 'slam': filter_params 'appearance.gain=1': feature filter "
                                     "'appearance' has no parameter 'gain'"))
      << r.output;
  EXPECT_TRUE(contains(r.output, "4 errors")) << r.output;
  // The list form and a ${filters} argument are checked the same way.
  const fs::path listed = write(dir / "listed.yaml",
                                "mspipe: 1\nargs:\n  filters: {default: \"epipolar,semantc\"}\nnodes:\n"
                                "  scene: {type: sensors.synthetic_endoscope, params: {frames: 30, tof: false}}\n"
                                "  slam: {type: slam.orb, params: {filters: [\"${filters}\"]}}\n"
                                "edges:\n  - scene.frames -> slam.frames\n");
  r = run_mspipe("validate " + listed.string());
  EXPECT_EQ(r.code, 78) << r.output;
  EXPECT_TRUE(contains(r.output, listed.string() + ":6:45: error: node 'slam': filters: unknown feature filter "
                                                   "'semantc' (did you mean 'semantic'?)"))
      << r.output;
  EXPECT_EQ(run_mspipe("validate " + listed.string() + " --set filters=epipolar,semantic").code, 0);
  // A filter selected twice, a parameter set twice: what no single element shows.
  const fs::path twice =
      write(dir / "twice.yaml", scene_into_slam(scene, "      filters: [epipolar, \"epipolar,semantic\"]\n"));
  r = run_mspipe("validate " + twice.string());
  EXPECT_EQ(r.code, 78) << r.output;
  EXPECT_TRUE(contains(r.output, "feature filter 'epipolar' is selected twice")) << r.output;
}

// The map form runs exactly as the list form with filter_params does.
TEST(Cli, TheMapFormOfFiltersRunsAsTheListFormWithFilterParams) {
  const fs::path dir = temp_dir("filters-map");
  const std::string scene = "frames: 40, tof: false, instruments: 1", serial = "      parallel: false\n";
  const fs::path map =
      write(dir / "map.yaml", scene_into_slam(scene, serial + "      filters: {epipolar: {threshold_px: "
                                                              "1.5, scale_factor: 1.3}, semantic: "
                                                              "{use_mask: false, classes: [1, 2]}}\n"));
  const fs::path list =
      write(dir / "list.yaml", scene_into_slam(scene, serial + "      filters: [epipolar, semantic]\n"
                                                               "      filter_params: [epipolar.threshold_"
                                                               "px=1.5, epipolar.scale_factor=1.3, "
                                                               "semantic.use_mask=false, \"semantic."
                                                               "classes=[1, 2]\"]\n"));
  Result a = run_mspipe("run " + map.string() + " --out " + (dir / "map").string() + " --quiet --sequential");
  ASSERT_EQ(a.code, 0) << a.output;
  Result b = run_mspipe("run " + list.string() + " --out " + (dir / "list").string() + " --quiet --sequential");
  ASSERT_EQ(b.code, 0) << b.output;
  EXPECT_EQ(read(dir / "map" / "trajectory.tum"), read(dir / "list" / "trajectory.tum"));
  const std::string metrics = read(dir / "map" / "metrics.json");
  EXPECT_TRUE(contains(metrics, "\"slam.rejected.epipolar\"")) << metrics;
  EXPECT_FALSE(read(dir / "map" / "trajectory.tum").empty());
  // The resolved pipeline keeps the settings and runs again as it is.
  const std::string resolved = read(dir / "map" / "pipeline.resolved.yaml");
  EXPECT_TRUE(contains(resolved, "epipolar.threshold_px=1.5")) << resolved;
  EXPECT_EQ(run_mspipe("validate " + (dir / "map" / "pipeline.resolved.yaml").string()).code, 0);
}

// A canned pipeline copied anywhere still finds mspipe's models: it names them
// ${MSPIPE_DATA}/models/... (the build tree has the installed layout).
TEST(Cli, ACopiedPipelineFindsTheModels) {
  const fs::path dir = temp_dir("copied");
  fs::copy_file(fs::path(MSPIPE_SOURCE_DIR) / "pipelines" / "segment_synthetic.yaml", dir / "mine.yaml",
                fs::copy_options::overwrite_existing);
  const Result r = run_mspipe("run " + (dir / "mine.yaml").string() + " --set frames=16 --out " +
                              (dir / "out").string() + " --quiet");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(read(dir / "out" / "metrics.json"), "\"semantic.items\": 16"))
      << read(dir / "out" / "metrics.json");
  // Elsewhere, or with MSPIPE_DATA pointing nowhere, the problem is named at its line and column.
  const Result nowhere = mspipe::testing::run_command("MSPIPE_DATA=/nonexistent " + shell_quote(MSPIPE_BIN) +
                                                      " validate " + (dir / "mine.yaml").string() + " 2>&1");
  EXPECT_EQ(nowhere.code, 78) << nowhere.output;
  EXPECT_TRUE(contains(nowhere.output, "mine.yaml:8:21: error: ${MSPIPE_DATA} is /nonexistent, which is not a folder"))
      << nowhere.output;
  const fs::path taken = write(dir / "taken.yaml", "mspipe: 1\nargs:\n  MSPIPE_DATA: {default: x}\nnodes: {}\n");
  EXPECT_TRUE(contains(run_mspipe("validate " + taken.string()).output, "argument name 'MSPIPE_DATA' is taken"));
}

TEST(Cli, RunWritesOutputsAndSetOverrides) {
  const fs::path dir = temp_dir("run");
  const fs::path file = write(dir / "count.yaml",
                              "mspipe: 1\nargs:\n  n: {default: 5}\nnodes:\n"
                              "  a: {type: test.counter, params: {count: \"${n}\"}}\n"
                              "  b: {type: test.collect, params: {file: values.txt}}\nedges:\n  - a.out -> b.in\n");
  const Result r = run_mspipe("run " + file.string() + " --set n=12 --out " + (dir / "out").string() + " --quiet");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output, "");  // --quiet: nothing but warnings and errors
  const std::string metrics = read(dir / "out" / "metrics.json");
  EXPECT_TRUE(contains(metrics, "\"b.count\": 12")) << metrics;
  EXPECT_TRUE(contains(metrics, "\"run.frames\": 12")) << metrics;
  EXPECT_TRUE(contains(metrics, "\"a.time_ms_median\": ")) << metrics;
  EXPECT_TRUE(contains(metrics, "\"b.time_ms_p95\": ")) << metrics;
  EXPECT_TRUE(contains(read(dir / "out" / "pipeline.resolved.yaml"), "count: 12"));
  EXPECT_EQ(read(dir / "out" / "values.txt").substr(0, 4), "0\n1\n");
  const Result bad = run_mspipe("run " + file.string() + " --set m=1 --out " + (dir / "out2").string());
  EXPECT_EQ(bad.code, 78) << bad.output;
  EXPECT_TRUE(contains(bad.output, "no argument 'm' (did you mean 'n'?)")) << bad.output;
}

// Artifacts stay inside --out: a name that climbs out or is absolute is refused, at configure where the
// stage checks it (util.write_csv) and at the latest when the stage asks for the path (test.collect).
TEST(Cli, ArtifactsOutsideTheOutputFolderAreRefused) {
  const fs::path dir = temp_dir("escape");
  const fs::path out = dir / "a" / "b";
  for (const std::string& name : {std::string("../../escaped.csv"), (dir / "escaped.csv").string()}) {
    for (const char* sink : {"util.write_csv", "test.collect"}) {
      const fs::path file = write(dir / "escape.yaml", std::string("mspipe: 1\nnodes:\n") +
                                                           "  a: {type: test.counter, params: {count: 3}}\n"
                                                           "  w: {type: " +
                                                           sink + ", params: {file: " + shell_quote(name) +
                                                           "}}\nedges:\n  - a.out -> w.in\n");
      const Result r = run_mspipe("run " + file.string() + " --out " + out.string());
      EXPECT_EQ(r.code, 78) << sink << " " << name << ": " << r.output;
      EXPECT_TRUE(contains(r.output, "is not inside the run's output folder")) << r.output;
      EXPECT_FALSE(fs::exists(dir / "escaped.csv")) << sink << " " << name;
    }
  }
}

TEST(Cli, ThrowingStageExits1NamingTheNode) {
  const fs::path dir = temp_dir("throw");
  const fs::path file = write(dir / "fail.yaml",
                              "mspipe: 1\nnodes:\n  a: {type: test.counter, params: {count: 100}}\n"
                              "  exploder: {type: test.fail, params: {at: 4}}\nedges:\n  - a.out -> exploder.in\n");
  for (const char* mode : {"", " --sequential"}) {
    const Result r = run_mspipe("run " + file.string() + mode + " --out " + (dir / "out").string());
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_TRUE(contains(r.output, "node 'exploder' failed: process: deliberate failure at item 4")) << r.output;
    EXPECT_TRUE(contains(read(dir / "out" / "metrics.json"), "\"run.status\": \"stage_failed\""));
  }
}

TEST(Cli, MalformedInputExits65AndGateExits3) {
  const fs::path dir = temp_dir("codes");
  const fs::path data =
      write(dir / "data.yaml",
            "mspipe: 1\nnodes:\n  a: {type: test.counter}\n"
            "  reader: {type: test.fail, params: {at: 1, kind: data}}\nedges:\n  - a.out -> reader.in\n");
  Result r = run_mspipe("run " + data.string() + " --out " + (dir / "o1").string());
  EXPECT_EQ(r.code, 65) << r.output;
  EXPECT_TRUE(contains(r.output, "input.txt:7: expected 8 columns, found 3")) << r.output;
  const fs::path gate = write(dir / "gate.yaml",
                              "mspipe: 1\nnodes:\n  a: {type: test.counter}\n"
                              "  b: {type: test.collect, params: {gate_max_sum: 1}}\nedges:\n  - a.out -> b.in\n");
  r = run_mspipe("run " + gate.string() + " --out " + (dir / "o2").string());
  EXPECT_EQ(r.code, 3) << r.output;
}

// A killed run leaves no half-written artifact; its hidden temporary files
// (issue 24: a 46 MB recording folder stayed for ever) are removed by the next
// run into the folder.
TEST(Cli, KilledMidWriteLeavesNoHalfWrittenArtifactAndTheNextRunCleansUp) {
  const fs::path dir = temp_dir("kill");
  const fs::path file = write(dir / "slow.yaml",
                              "mspipe: 1\nnodes:\n  a: {type: test.counter, params: {count: 3}}\n"
                              "  w: {type: test.slow_writer, params: {file: report.txt, chunks: 100, chunk_ms: 50}}\n"
                              "edges:\n  - a.out -> w.in\n");
  const fs::path out = dir / "out";
  const pid_t pid = spawn({"run", file.string(), "--out", out.string()}, dir / "log.txt");
  ASSERT_TRUE(wait_for([&] { return fs::exists(out) && has_partial_file(out); }, 20)) << read(dir / "log.txt");
  ::kill(pid, SIGKILL);
  wait_exit(pid);
  EXPECT_FALSE(fs::exists(out / "report.txt"));
  EXPECT_FALSE(fs::exists(out / "metrics.json"));
  EXPECT_TRUE(fs::exists(out / "pipeline.resolved.yaml"));  // written whole before the run started
  ASSERT_TRUE(has_partial_file(out));

  const fs::path quick = write(dir / "quick.yaml",
                               "mspipe: 1\nnodes:\n  a: {type: test.counter, params: {count: 3}}\n"
                               "  c: {type: test.collect, params: {file: values.txt}}\nedges:\n  - a.out -> c.in\n");
  const Result r = run_mspipe("run " + quick.string() + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "removed 1 temporary leftover(s) of an interrupted run")) << r.output;
  EXPECT_FALSE(has_partial_file(out));
  EXPECT_TRUE(contains(read(out / "pipeline.resolved.yaml"), "values.txt"));  // the new run's, not the killed one's
}

// Issue 24: two runs into one --out at once mixed their outputs (the resolved
// pipeline of one, the metrics of the other). The second is refused.
TEST(Cli, TwoRunsIntoOneFolderAtOnceTheSecondIsRefused) {
  const fs::path dir = temp_dir("concurrent");
  const fs::path file =
      write(dir / "long.yaml",
            "mspipe: 1\nnodes:\n  a: {type: test.counter, params: {count: 100000000, sleep_us: 200}}\n"
            "  c: {type: test.collect, params: {file: first.txt}}\nedges:\n  - a.out -> c.in\n");
  const fs::path other = write(dir / "other.yaml",
                               "mspipe: 1\nnodes:\n  a: {type: test.counter, params: {count: 3}}\n"
                               "  c: {type: test.collect, params: {file: second.txt}}\nedges:\n  - a.out -> c.in\n");
  const fs::path out = dir / "out";
  const pid_t pid = spawn({"run", file.string(), "--out", out.string()}, dir / "log.txt");
  ASSERT_TRUE(wait_for([&] { return fs::exists(out / "pipeline.resolved.yaml"); }, 30)) << read(dir / "log.txt");
  const Result second = run_mspipe("run " + other.string() + " --out " + out.string());
  ::kill(pid, SIGINT);
  EXPECT_EQ(wait_exit(pid), 130) << read(dir / "log.txt");
  EXPECT_EQ(second.code, 65) << second.output;
  EXPECT_TRUE(contains(
      second.output, out.string() + ": the output folder is in use by another mspipe run (pid " + std::to_string(pid)))
      << second.output;
  EXPECT_FALSE(fs::exists(out / "second.txt"));
  EXPECT_TRUE(contains(read(out / "pipeline.resolved.yaml"), "first.txt"));
  EXPECT_TRUE(contains(read(out / "metrics.json"), "\"run.status\": \"interrupted\""));
}

// Issue 24: a second run into a used folder left the first run's artifacts
// beside its own metrics. It replaces them whole, and leaves files that no run
// wrote (naming them).
TEST(Cli, ARunIntoAUsedFolderReplacesThePreviousRunsOutputsWhole) {
  const fs::path dir = temp_dir("replace");
  const fs::path out = dir / "out";
  fs::create_directories(out);
  write(out / "notes.txt", "the user's own file\n");
  const fs::path first = write(dir / "first.yaml",
                               "mspipe: 1\nnodes:\n  a: {type: test.counter, params: {count: 3}}\n"
                               "  c: {type: test.collect, params: {file: values.txt}}\n"
                               "  w: {type: test.slow_writer, params: {file: sub/first.txt, chunks: 1, chunk_ms: 0}}\n"
                               "edges:\n  - a.out -> c.in\n  - a.out -> w.in\n");
  const fs::path second = write(dir / "second.yaml",
                                "mspipe: 1\nnodes:\n  a: {type: test.counter, params: {count: 3}}\n"
                                "  w: {type: test.slow_writer, params: {file: second.txt, chunks: 1, chunk_ms: 0}}\n"
                                "edges:\n  - a.out -> w.in\n");
  Result r = run_mspipe("run " + first.string() + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  ASSERT_TRUE(fs::exists(out / "values.txt"));
  ASSERT_TRUE(fs::exists(out / "sub" / "first.txt"));
  EXPECT_TRUE(contains(r.output, "also holds notes.txt, which this run did not write")) << r.output;
  r = run_mspipe("run " + second.string() + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "replacing the outputs of the previous run")) << r.output;
  EXPECT_FALSE(fs::exists(out / "values.txt"));
  EXPECT_FALSE(fs::exists(out / "sub"));
  EXPECT_TRUE(fs::exists(out / "second.txt"));
  EXPECT_TRUE(fs::exists(out / "notes.txt"));
  EXPECT_TRUE(contains(read(out / "pipeline.resolved.yaml"), "second.txt"));
}

// A run must not replace what it reads: an input inside an output of the
// previous run in its --out is refused before anything is removed.
TEST(Cli, ARunThatReadsThePreviousRunsOutputIsRefusedBeforeRemovingIt) {
  const fs::path dir = temp_dir("reads-previous");
  const fs::path out = dir / "out";
  const fs::path first = write(dir / "first.yaml",
                               "mspipe: 1\nnodes:\n  a: {type: test.counter, params: {count: 3}}\n"
                               "  c: {type: test.collect, params: {file: values.txt}}\nedges:\n  - a.out -> c.in\n");
  Result r = run_mspipe("run " + first.string() + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const fs::path reader = write(dir / "reader.yaml",
                                "mspipe: 1\nnodes:\n  a: {type: test.counter, params: {count: 3}}\n"
                                "  p: {type: test.params, params: {dataset: " +
                                    (out / "values.txt").string() + "}}\nedges:\n  - a.out -> p.in\n");
  r = run_mspipe("run " + reader.string() + " --out " + out.string());
  EXPECT_EQ(r.code, 65) << r.output;
  EXPECT_TRUE(contains(r.output, "node 'p', parameter 'dataset': " + (out / "values.txt").string() + " is inside " +
                                     (out / "values.txt").string() + ", an output of the previous run"))
      << r.output;
  EXPECT_TRUE(fs::exists(out / "values.txt"));
  EXPECT_TRUE(contains(read(out / "pipeline.resolved.yaml"), "values.txt"));  // the first run's, untouched
}

TEST(Cli, InterruptStopsSourcesAndFlushesOutputs) {
  const fs::path dir = temp_dir("interrupt");
  const fs::path file =
      write(dir / "long.yaml",
            "mspipe: 1\nnodes:\n  a: {type: test.counter, params: {count: 100000000, sleep_us: 200}}\n"
            "  w: {type: test.slow_writer, params: {file: report.txt, chunks: 3, chunk_ms: 10}}\n"
            "  c: {type: test.collect, params: {file: values.txt}}\n"
            "edges:\n  - a.out -> w.in\n  - a.out -> c.in\n");
  const fs::path out = dir / "out";
  const pid_t pid = spawn({"run", file.string(), "--out", out.string()}, dir / "log.txt");
  // Interrupt once the run has started (slow machines take a while to load plugins).
  ASSERT_TRUE(wait_for([&] { return fs::exists(out / "pipeline.resolved.yaml"); }, 30));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(pid, SIGINT);
  EXPECT_EQ(wait_exit(pid), 130) << read(dir / "log.txt");
  const std::string report = read(out / "report.txt");
  EXPECT_TRUE(contains(report, "complete")) << report;
  const std::string metrics = read(out / "metrics.json");
  EXPECT_TRUE(contains(metrics, "\"run.status\": \"interrupted\"")) << metrics;
  EXPECT_FALSE(has_partial_file(out));
  EXPECT_FALSE(read(out / "values.txt").empty());
}

// Issue 24: SIGHUP (a closed terminal) had no handler: the run died without metrics.json.
TEST(Cli, HangupEndsTheRunLikeAnInterruptWith129) {
  const fs::path dir = temp_dir("hangup");
  const fs::path file =
      write(dir / "long.yaml",
            "mspipe: 1\nnodes:\n  a: {type: test.counter, params: {count: 100000000, sleep_us: 200}}\n"
            "  c: {type: test.collect, params: {file: values.txt}}\nedges:\n  - a.out -> c.in\n");
  const fs::path out = dir / "out";
  const pid_t pid = spawn({"run", file.string(), "--out", out.string()}, dir / "log.txt");
  ASSERT_TRUE(wait_for([&] { return fs::exists(out / "pipeline.resolved.yaml"); }, 30));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ::kill(pid, SIGHUP);
  EXPECT_EQ(wait_exit(pid), 129) << read(dir / "log.txt");
  const std::string metrics = read(out / "metrics.json");
  EXPECT_TRUE(contains(metrics, "\"run.status\": \"interrupted\"")) << metrics;
  EXPECT_FALSE(read(out / "values.txt").empty());
}

// Issue 24: an output folder that cannot be written gave exit 1 naming a hidden
// temporary file, without the reason.
TEST(Cli, UnwritableOutputFolderIs65NamingTheFileAndTheReason) {
  const fs::path dir = temp_dir("read-only");
  const fs::path out = dir / "out";
  fs::create_directories(out);
  const fs::path file = write(dir / "p.yaml",
                              "mspipe: 1\nnodes:\n  a: {type: test.counter}\n  c: {type: test.collect}\n"
                              "edges:\n  - a.out -> c.in\n");
  // chmod is enough for a user; root writes anyway, so there the folder is made immutable.
  fs::permissions(out, fs::perms::owner_read | fs::perms::owner_exec);
  const bool root = ::geteuid() == 0;
  if (root && std::system(("chattr +i " + shell_quote(out.string()) + " 2>/dev/null").c_str()) != 0) {
    fs::permissions(out, fs::perms::owner_all);
    GTEST_SKIP() << "running as root without chattr: cannot make a folder unwritable";
  }
  const Result r = run_mspipe("run " + file.string() + " --out " + out.string());
  if (root) std::system(("chattr -i " + shell_quote(out.string())).c_str());
  fs::permissions(out, fs::perms::owner_all);
  EXPECT_EQ(r.code, 65) << r.output;
  EXPECT_TRUE(contains(r.output, out.string() + ": cannot write into this output folder: cannot create .mspipe-run: " +
                                     (root ? "Operation not permitted" : "Permission denied")))
      << r.output;
}

TEST(Cli, DemoPipelineRunsIdenticallyInBothModes) {
  // The demo on the synthetic scene, short: the recorded sequence and the
  // evaluation must be the same whether nodes run on one thread or many.
  const fs::path dir = temp_dir("demo");
  const std::string demo = std::string(MSPIPE_SOURCE_DIR) + "/pipelines/demo.yaml --set frames=12 --quiet";
  Result r = run_mspipe("run " + demo + " --out " + (dir / "par").string(), "");
  ASSERT_EQ(r.code, 0) << r.output;
  r = run_mspipe("run " + demo + " --sequential --out " + (dir / "seq").string(), "");
  ASSERT_EQ(r.code, 0) << r.output;
  std::size_t compared = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir / "par" / "synthetic")) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), dir / "par");
    ASSERT_TRUE(fs::exists(dir / "seq" / rel)) << rel;
    EXPECT_EQ(read(e.path()), read(dir / "seq" / rel)) << rel;
    ++compared;
  }
  EXPECT_GT(compared, 12u * 5);  // rgb, right, depth, labels, mask per frame
  EXPECT_EQ(read(dir / "par" / "aligned.tum"), read(dir / "seq" / "aligned.tum"));
  EXPECT_TRUE(contains(read(dir / "par" / "metrics.json"), "\"kinematics_error.matched\": 12"));
}

TEST(Cli, UsageErrorsExit2AndHelpWorksEverywhere) {
  EXPECT_EQ(run_mspipe("frobnicate").code, 2);
  EXPECT_TRUE(contains(run_mspipe("valdate x.yaml").output, "did you mean 'validate'?"));
  EXPECT_EQ(run_mspipe("run").code, 2);
  EXPECT_EQ(run_mspipe("run /nonexistent.yaml").code, 2);
  EXPECT_EQ(run_mspipe("plugins --bogus").code, 2);
  EXPECT_EQ(run_mspipe("run x.yaml --set novalue").code, 2);
  for (const char* cmd : {"run", "validate", "plugins", "inspect", "graph"}) {
    const Result r = run_mspipe(std::string(cmd) + " --help");
    EXPECT_EQ(r.code, 0) << cmd;
    EXPECT_TRUE(contains(r.output, std::string("usage: mspipe ") + cmd)) << r.output;
  }
  EXPECT_EQ(run_mspipe("--help").code, 0);
  const Result v = run_mspipe("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_TRUE(contains(v.output, "mspipe 0.1.0 (plugin ABI 3")) << v.output;
}
