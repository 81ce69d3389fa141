// The Stage API: the one header a stage author needs (with plugin.hpp for the
// registration macros and the payload headers for the data types).
//
// A stage declares its typed ports and parameter schema in a static
// `spec()`; the runtime validates pipelines against the declarations before
// creating any stage. Then, per node: construct, configure(params) once,
// process() per item, finish() once at end of stream.
//
//   class Scale : public mspipe::Stage {
//    public:
//     static mspipe::StageSpec spec() {
//       return mspipe::StageSpec("example.scale", "Multiplies each number by a factor")
//           .input<mspipe::Scalar>("in", "numbers")
//           .output<mspipe::Scalar>("out", "scaled numbers")
//           .param(mspipe::ParamSpec::real("factor", 2.0).help("multiplier"));
//     }
//     void configure(const mspipe::Params& p) override { factor_ = p.real("factor"); }
//     mspipe::Flow process(const mspipe::Inputs& in, mspipe::Outputs& out) override {
//       out.emit("out", mspipe::Scalar{in.get<mspipe::Scalar>("in")->value * factor_}, in.timestamp("in"));
//       return mspipe::Flow::kContinue;
//     }
//    private:
//     double factor_ = 1;
//   };
//   MSPIPE_STAGE(Scale)
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "mspipe/error.hpp"
#include "mspipe/export.hpp"
#include "mspipe/extension.hpp"
#include "mspipe/params.hpp"
#include "mspipe/payload.hpp"

namespace mspipe {

/// How an input port is fed.
enum PortFlags : unsigned {
  kPortDefault = 0,
  /// May be left unconnected; then Inputs::get() returns nullptr.
  kPortOptional = 1u << 0,
  /// Carries one value for the whole stream (a calibration, a model): the node
  /// waits until the producer has finished and passes its last value with every
  /// item. Without this flag an input is a stream, zipped with the other
  /// streaming inputs: one item from each per process() call.
  kPortLatched = 1u << 1,
};

struct MSPIPE_API PortSpec {
  std::string name;
  std::string type;  ///< payload type name, or "*" for any (inputs only)
  std::string help;
  unsigned flags = kPortDefault;
  /// Outputs only: the type is the type of whatever feeds this input port.
  std::string same_as;

  bool optional() const { return (flags & kPortOptional) != 0; }
  bool latched() const { return (flags & kPortLatched) != 0; }
};

/// A stage type's declaration: what `mspipe inspect` shows and what pipelines
/// are validated against.
class MSPIPE_API StageSpec {
 public:
  StageSpec(std::string type, std::string summary);

  template <class T>
  StageSpec& input(std::string name, std::string help, unsigned flags = kPortDefault) {
    return add_input(std::move(name), std::string(payload_name<T>()), std::move(help), flags);
  }
  /// An input that accepts every payload type.
  StageSpec& input_any(std::string name, std::string help, unsigned flags = kPortDefault) {
    return add_input(std::move(name), std::string(kAnyType), std::move(help), flags);
  }
  template <class T>
  StageSpec& output(std::string name, std::string help) {
    return add_output(std::move(name), std::string(payload_name<T>()), std::move(help), {});
  }
  /// An output whose type is that of the input port `input_name` (pass-through stages).
  StageSpec& output_same_as(std::string name, std::string input_name, std::string help) {
    return add_output(std::move(name), std::string(kAnyType), std::move(help), std::move(input_name));
  }
  StageSpec& param(ParamSpec spec);
  /// Longer text for `mspipe inspect`.
  StageSpec& description(std::string text);

  const std::string& type() const { return type_; }
  const std::string& summary() const { return summary_; }
  const std::string& description_text() const { return description_; }
  const std::vector<PortSpec>& inputs() const { return inputs_; }
  const std::vector<PortSpec>& outputs() const { return outputs_; }
  const std::vector<ParamSpec>& params() const { return params_; }
  bool is_source() const { return inputs_.empty(); }

  /// Index of the port or parameter with that name, or -1.
  int input_index(std::string_view name) const;
  int output_index(std::string_view name) const;
  const ParamSpec* find_param(std::string_view name) const;

 private:
  StageSpec& add_input(std::string name, std::string type, std::string help, unsigned flags);
  StageSpec& add_output(std::string name, std::string type, std::string help, std::string same_as);
  std::string type_;
  std::string summary_;
  std::string description_;
  std::vector<PortSpec> inputs_;
  std::vector<PortSpec> outputs_;
  std::vector<ParamSpec> params_;
};

/// What a process() call returns.
enum class Flow {
  kContinue,     ///< call again (sources) / keep feeding me
  kEndOfStream,  ///< this node is done: finish() follows, consumers see end of stream
};

/// The items of one process() call: one packet per connected streaming input,
/// the value of every latched input; nothing for unconnected optional inputs.
class MSPIPE_API Inputs {
 public:
  Inputs(const StageSpec& spec, const Packet* const* packets) : spec_(&spec), packets_(packets) {}

  /// The payload on that input; nullptr for an unconnected optional input.
  /// Throws UsageError when the packet is not a T.
  template <class T>
  std::shared_ptr<const T> get(std::string_view port) const {
    return get<T>(static_cast<std::size_t>(index(port)));
  }
  template <class T>
  std::shared_ptr<const T> get(std::size_t port) const {
    const Packet* p = packets_[port];
    if (p == nullptr) return nullptr;
    if (p->type != payload_name<T>()) type_error(port, payload_name<T>(), p->type);
    return std::static_pointer_cast<const T>(p->data);
  }
  /// The packet itself (for stages that forward any type); nullptr if unconnected.
  const Packet* packet(std::string_view port) const { return packets_[index(port)]; }
  const Packet* packet(std::size_t port) const { return packets_[port]; }
  bool connected(std::string_view port) const { return packets_[index(port)] != nullptr; }
  /// The packet's timestamp (NaN when unstamped or unconnected).
  double timestamp(std::string_view port) const;

 private:
  int index(std::string_view port) const;
  [[noreturn]] void type_error(std::size_t port, std::string_view wanted, std::string_view got) const;
  const StageSpec* spec_;
  const Packet* const* packets_;
};

/// Where a process() or finish() call emits. Emitted values are immutable from
/// then on and may be shared by many consumers.
class MSPIPE_API Outputs {
 public:
  explicit Outputs(const StageSpec& spec);

  template <class T>
  void emit(std::string_view port, std::shared_ptr<const T> value,
            double timestamp = std::numeric_limits<double>::quiet_NaN()) {
    emit_packet(static_cast<std::size_t>(index(port)), Packet::of<T>(std::move(value), timestamp));
  }
  template <class T>
  void emit(std::string_view port, std::shared_ptr<T> value,
            double timestamp = std::numeric_limits<double>::quiet_NaN()) {
    emit<T>(port, std::shared_ptr<const T>(std::move(value)), timestamp);
  }
  /// Emits a copy of `value` (moved in).
  template <class T, class = std::enable_if_t<!std::is_pointer_v<std::decay_t<T>>>>
  void emit(std::string_view port, T&& value, double timestamp = std::numeric_limits<double>::quiet_NaN()) {
    using V = std::decay_t<T>;
    emit<V>(port, std::make_shared<const V>(std::forward<T>(value)), timestamp);
  }
  /// Emits an existing packet (forwarding stages). Checked against the port type.
  void emit_packet(std::string_view port, Packet packet) {
    emit_packet(static_cast<std::size_t>(index(port)), std::move(packet));
  }
  void emit_packet(std::size_t port, Packet packet);

  // --- for the runtime ----------------------------------------------------
  /// Resolved type of every output (for `same_as` ports), set before running.
  void set_resolved_types(std::vector<std::string> types) { resolved_ = std::move(types); }
  std::vector<Packet>& emitted(std::size_t port) { return emitted_[port]; }
  std::size_t port_count() const { return emitted_.size(); }
  bool empty() const;
  void clear();

 private:
  int index(std::string_view port) const;
  const StageSpec* spec_;
  std::vector<std::string> resolved_;
  std::vector<std::vector<Packet>> emitted_;
};

/// The runtime's services to a stage, valid from configure() on.
class MSPIPE_API StageContext {
 public:
  virtual ~StageContext();
  /// The node's name in the pipeline.
  virtual const std::string& node_name() const = 0;
  /// Where an artifact named `file_name` goes in the run's output folder.
  /// Write it with AtomicFile (artifact.hpp) so it appears whole or not at all.
  virtual std::filesystem::path artifact_path(const std::string& file_name) const = 0;
  /// Reports `<node>.<name>` into metrics.json (last value wins).
  virtual void metric(const std::string& name, double value) = 0;
  virtual void metric(const std::string& name, const std::string& value) = 0;
  virtual void info(const std::string& message) = 0;
  virtual void warn(const std::string& message) = 0;
  /// Sources: how many items the stream will have, for the progress line.
  virtual void expect_items(std::uint64_t total) = 0;
  /// Records that a declared quality gate failed: the run completes, exit 3.
  virtual void fail_quality_gate(const std::string& why) = 0;
  /// True once the user asked to stop (Ctrl-C): sources should end their stream.
  virtual bool stop_requested() const = 0;
  /// The extensions of the loaded plugins (extension.hpp), for a stage that
  /// uses extensions other plugins offer (slam.orb's feature filters). The
  /// default is an empty catalog, for contexts without a registry.
  virtual const ExtensionCatalog& extensions() const;
};

/// Base of every stage. Stages are constructed by the runtime (default
/// constructor), then configured once; a constructor must not do real work.
class MSPIPE_API Stage {
 public:
  Stage() = default;
  Stage(const Stage&) = delete;
  Stage& operator=(const Stage&) = delete;
  virtual ~Stage();

  /// Called once before any item, with values already checked against spec().
  /// Throw ConfigError for an invalid combination, DataError for unreadable input.
  virtual void configure(const Params& params);
  /// One item (sources: produce the next item, or return kEndOfStream).
  virtual Flow process(const Inputs& in, Outputs& out) = 0;
  /// End of stream: flush what is buffered, write artifacts.
  virtual void finish(Outputs& out);

  StageContext& context() const;
  /// Set by the runtime (or a test harness) before configure().
  void attach_context(StageContext* context) { context_ = context; }

 private:
  StageContext* context_ = nullptr;
};

}  // namespace mspipe
