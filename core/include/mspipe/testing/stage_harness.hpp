// A test harness for one stage (as GStreamer's GstHarness): the runtime's
// part played in-process, so a stage's test needs no pipeline file, no plugin
// loading and no run folder. Link mspipe::testing.
//
//   auto h = mspipe::testing::StageHarness::of<Scale>();
//   h.set("factor", 3.0).configure();            // checked against Scale::spec()
//   h.push("in", mspipe::Scalar{2.0}, 0.1);      // one process() call
//   h.finish();
//   EXPECT_EQ(h.outputs<mspipe::Scalar>("out")[0]->value, 6.0);
//   EXPECT_EQ(h.metric("mean"), 6.0);            // what the stage reported
//
// Parameters are checked as a pipeline's are (type, bounds, required ones);
// inputs and outputs are checked against the declared ports and types; a
// latched input keeps its value for every later call, as in a run.
// Artifacts go to a fresh folder, removed with the harness unless kept.
#pragma once

#include <cstddef>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "mspipe/export.hpp"
#include "mspipe/extension.hpp"
#include "mspipe/params.hpp"
#include "mspipe/payload.hpp"
#include "mspipe/stage.hpp"

namespace mspipe {
class Registry;
}

namespace mspipe::testing {

class MSPIPE_API StageHarness {
 public:
  /// A stage of class S (with static spec() and a default constructor).
  template <class S>
  static StageHarness of() {
    return StageHarness(S::spec(), std::make_shared<S>());
  }
  /// A stage type of a registry (e.g. one a loaded plugin offers); the
  /// registry's extensions are the stage's. Throws UsageError for an unknown type.
  static StageHarness from(const Registry& registry, const std::string& type);
  StageHarness(StageSpec spec, std::shared_ptr<Stage> stage);
  ~StageHarness();
  StageHarness(StageHarness&&) noexcept;
  StageHarness& operator=(StageHarness&&) = delete;
  StageHarness(const StageHarness&) = delete;
  StageHarness& operator=(const StageHarness&) = delete;

  // --- before configure() ---
  /// A parameter's value, as a pipeline would give it (the spec's defaults otherwise).
  StageHarness& set(const std::string& name, ParamValue value);
  /// The node's name (default: the stage type's last word), as messages show it.
  StageHarness& named(std::string node_name);
  /// Where artifacts go instead of a temporary folder (then kept).
  StageHarness& artifacts_in(std::filesystem::path folder);
  /// Keeps the temporary artifact folder after the harness is gone (to look at it).
  StageHarness& keep_artifacts();
  /// The extensions the stage finds (StageContext::extensions()); not owned.
  StageHarness& with_extensions(const ExtensionCatalog& catalog);
  /// Checks the parameters against the spec (ConfigError listing every
  /// problem, as `mspipe validate` would) and calls configure().
  StageHarness& configure();

  // --- items ---
  /// Sets the value of a latched input (a calibration, a model): every later call sees it.
  template <class T>
  StageHarness& latch(const std::string& port, T value, double timestamp = kNoTime) {
    return latch_packet(port, Packet::of<T>(std::make_shared<const T>(std::move(value)), timestamp));
  }
  StageHarness& latch_packet(const std::string& port, Packet packet);
  /// One process() call with `value` on the stage's only streaming input.
  template <class T>
  Flow push(const std::string& port, T value, double timestamp = kNoTime) {
    return push_packets({{port, Packet::of<T>(std::make_shared<const T>(std::move(value)), timestamp)}});
  }
  /// One process() call with one packet for each connected streaming input
  /// (the others are unconnected: they must be optional). Configures first
  /// when configure() was not called.
  Flow push_packets(const std::map<std::string, Packet>& items);
  /// A source: process() until it ends its stream or `max_calls` calls; the calls made.
  std::size_t run_source(std::size_t max_calls = std::numeric_limits<std::size_t>::max());
  /// Ends the stream: finish() (once; later calls do nothing).
  StageHarness& finish();
  /// Makes stop_requested() true, as Ctrl-C does in a run.
  void request_stop() { stop_ = true; }

  // --- what the stage did ---
  /// Everything emitted on an output port, in order.
  const std::vector<Packet>& packets(const std::string& port) const;
  /// The values emitted on an output, as T (UsageError naming the port when another type was emitted).
  template <class T>
  std::vector<std::shared_ptr<const T>> outputs(const std::string& port) const {
    std::vector<std::shared_ptr<const T>> values;
    for (const Packet& p : packets(port)) {
      if (p.type != payload_name<T>()) type_error(port, payload_name<T>(), p.type);
      values.push_back(std::static_pointer_cast<const T>(p.data));
    }
    return values;
  }
  /// A number the stage reported with metric() (without the node's prefix), or nullopt.
  std::optional<double> metric(const std::string& name) const;
  std::optional<std::string> text_metric(const std::string& name) const;
  const std::vector<std::string>& infos() const { return infos_; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  /// Quality gates the stage failed (fail_quality_gate): a run would exit 3.
  const std::vector<std::string>& failed_gates() const { return failed_gates_; }
  /// The path of an artifact the stage wrote (or would write).
  std::filesystem::path artifact(const std::string& file_name) const;
  /// What the stage announced with expect_items(), or nullopt.
  std::optional<std::uint64_t> expected_items() const { return expected_; }
  Stage& stage() { return *stage_; }
  const StageSpec& spec() const { return spec_; }

  static constexpr double kNoTime = std::numeric_limits<double>::quiet_NaN();

 private:
  class Context;
  [[noreturn]] void type_error(const std::string& port, std::string_view wanted, std::string_view got) const;
  Flow call_process(const std::vector<const Packet*>& packets);
  void collect(Outputs& outputs);

  StageSpec spec_;
  std::shared_ptr<Stage> stage_;
  std::unique_ptr<Context> context_;
  Params params_;
  std::string node_name_;
  std::filesystem::path artifacts_;
  bool own_artifacts_ = false, keep_artifacts_ = false;
  const ExtensionCatalog* extensions_ = nullptr;
  bool configured_ = false, finished_ = false, ended_ = false, stop_ = false;
  std::map<std::string, Packet> latched_;
  std::vector<std::vector<Packet>> emitted_;  ///< per output port
  std::map<std::string, std::variant<double, std::string>> metrics_;
  std::vector<std::string> infos_, warnings_, failed_gates_;
  std::optional<std::uint64_t> expected_;
};

}  // namespace mspipe::testing
