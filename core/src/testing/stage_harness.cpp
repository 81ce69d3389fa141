#include "mspipe/testing/stage_harness.hpp"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdlib>

#include "mspipe/error.hpp"
#include "mspipe/runtime/registry.hpp"

namespace mspipe::testing {

namespace fs = std::filesystem;

// The runtime's services, recorded in the harness.
class StageHarness::Context final : public StageContext {
 public:
  explicit Context(StageHarness& h) : h_(h) {}
  const std::string& node_name() const override { return h_.node_name_; }
  fs::path artifact_path(const std::string& file_name) const override {
    const fs::path name = fs::path(file_name).lexically_normal();
    if (name.is_absolute() || (!name.empty() && *name.begin() == ".."))
      throw ConfigError("artifact '" + file_name +
                        "' is not inside the run's output folder (--out): give a relative name without '..'");
    return h_.artifacts_ / name;
  }
  void metric(const std::string& name, double value) override { h_.metrics_[name] = value; }
  void metric(const std::string& name, const std::string& value) override { h_.metrics_[name] = value; }
  void info(const std::string& message) override { h_.infos_.push_back(message); }
  void warn(const std::string& message) override { h_.warnings_.push_back(message); }
  void expect_items(std::uint64_t total) override { h_.expected_ = total; }
  void fail_quality_gate(const std::string& why) override { h_.failed_gates_.push_back(why); }
  bool stop_requested() const override { return h_.stop_; }
  const ExtensionCatalog& extensions() const override {
    return h_.extensions_ ? *h_.extensions_ : empty_extension_catalog();
  }

 private:
  StageHarness& h_;
};

namespace {

fs::path fresh_folder() {
  static std::atomic<unsigned> counter{0};
  const fs::path base = fs::temp_directory_path();
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const fs::path p = base / ("mspipe-harness-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::error_code ec;
    if (fs::create_directory(p, ec)) return p;
  }
  throw Error("StageHarness: cannot make a temporary folder in " + base.string());
}

std::string last_word(const std::string& type) {
  const std::size_t dot = type.rfind('.');
  return dot == std::string::npos ? type : type.substr(dot + 1);
}

}  // namespace

StageHarness StageHarness::from(const Registry& registry, const std::string& type) {
  const StageType* t = registry.find(type);
  if (t == nullptr) throw UsageError("StageHarness: no stage type '" + type + "' in the registry");
  StageHarness h(t->spec, registry.create(*t));
  h.with_extensions(registry);
  return h;
}

StageHarness::StageHarness(StageSpec spec, std::shared_ptr<Stage> stage)
    : spec_(std::move(spec)), stage_(std::move(stage)), params_(spec_.params()), node_name_(last_word(spec_.type())) {
  if (!stage_) throw UsageError("StageHarness: no stage for type '" + spec_.type() + "'");
  emitted_.resize(spec_.outputs().size());
}

StageHarness::StageHarness(StageHarness&& other) noexcept
    : spec_(std::move(other.spec_)),
      stage_(std::move(other.stage_)),
      params_(std::move(other.params_)),
      node_name_(std::move(other.node_name_)),
      artifacts_(std::move(other.artifacts_)),
      own_artifacts_(other.own_artifacts_),
      keep_artifacts_(other.keep_artifacts_),
      extensions_(other.extensions_),
      configured_(other.configured_),
      finished_(other.finished_),
      ended_(other.ended_),
      stop_(other.stop_),
      latched_(std::move(other.latched_)),
      emitted_(std::move(other.emitted_)),
      metrics_(std::move(other.metrics_)),
      infos_(std::move(other.infos_)),
      warnings_(std::move(other.warnings_)),
      failed_gates_(std::move(other.failed_gates_)),
      expected_(other.expected_) {
  other.own_artifacts_ = false;
  if (configured_) {  // the stage holds a pointer to the context: give it ours
    context_ = std::make_unique<Context>(*this);
    stage_->attach_context(context_.get());
  }
}

StageHarness::~StageHarness() {
  stage_.reset();  // its destructor may still use the context
  if (own_artifacts_ && !keep_artifacts_) {
    std::error_code ec;
    fs::remove_all(artifacts_, ec);
  }
}

StageHarness& StageHarness::set(const std::string& name, ParamValue value) {
  if (configured_) throw UsageError("StageHarness::set('" + name + "') after configure()");
  if (spec_.find_param(name) == nullptr)
    throw UsageError("StageHarness: stage " + spec_.type() + " has no parameter '" + name + "'");
  params_.set(name, std::move(value));
  return *this;
}

StageHarness& StageHarness::named(std::string node_name) {
  node_name_ = std::move(node_name);
  return *this;
}

StageHarness& StageHarness::artifacts_in(fs::path folder) {
  if (own_artifacts_) {
    std::error_code ec;
    fs::remove_all(artifacts_, ec);
  }
  fs::create_directories(folder);
  artifacts_ = std::move(folder);
  own_artifacts_ = false;
  return *this;
}

StageHarness& StageHarness::keep_artifacts() {
  keep_artifacts_ = true;
  return *this;
}

StageHarness& StageHarness::with_extensions(const ExtensionCatalog& catalog) {
  extensions_ = &catalog;
  return *this;
}

StageHarness& StageHarness::configure() {
  if (configured_) throw UsageError("StageHarness::configure() called twice");
  const std::vector<std::string> problems = validate_params(spec_.params(), params_);
  if (!problems.empty()) {
    std::string message = "stage " + spec_.type() + ": ";
    for (std::size_t i = 0; i < problems.size(); ++i) message += (i ? "; " : "") + problems[i];
    throw ConfigError(message);
  }
  if (artifacts_.empty()) {
    artifacts_ = fresh_folder();
    own_artifacts_ = true;
  }
  context_ = std::make_unique<Context>(*this);
  stage_->attach_context(context_.get());
  configured_ = true;
  stage_->configure(params_);
  return *this;
}

StageHarness& StageHarness::latch_packet(const std::string& port, Packet packet) {
  const int i = spec_.input_index(port);
  if (i < 0) throw UsageError("StageHarness: stage " + spec_.type() + " has no input '" + port + "'");
  const PortSpec& p = spec_.inputs()[static_cast<std::size_t>(i)];
  if (!p.latched())
    throw UsageError("StageHarness: input '" + port + "' of " + spec_.type() + " is a stream: push() it");
  if (p.type != kAnyType && packet.type != p.type)
    throw UsageError("StageHarness: input '" + port + "' takes " + p.type + ", got " + std::string(packet.type));
  latched_[port] = std::move(packet);
  return *this;
}

Flow StageHarness::push_packets(const std::map<std::string, Packet>& items) {
  if (!configured_) configure();
  if (finished_ || ended_) throw UsageError("StageHarness: push after the stream ended");
  std::vector<const Packet*> packets(spec_.inputs().size(), nullptr);
  for (const auto& [port, packet] : items) {
    const int i = spec_.input_index(port);
    if (i < 0) throw UsageError("StageHarness: stage " + spec_.type() + " has no input '" + port + "'");
    const PortSpec& p = spec_.inputs()[static_cast<std::size_t>(i)];
    if (p.latched()) throw UsageError("StageHarness: input '" + port + "' is latched: latch() it");
    if (p.type != kAnyType && packet.type != p.type)
      throw UsageError("StageHarness: input '" + port + "' takes " + p.type + ", got " + std::string(packet.type));
    packets[static_cast<std::size_t>(i)] = &packet;
  }
  for (std::size_t i = 0; i < spec_.inputs().size(); ++i) {
    const PortSpec& p = spec_.inputs()[i];
    if (p.latched()) {
      auto it = latched_.find(p.name);
      if (it != latched_.end()) packets[i] = &it->second;
    }
    if (packets[i] == nullptr && !p.optional())
      throw UsageError("StageHarness: required input '" + p.name + "' of " + spec_.type() + " has no item");
  }
  return call_process(packets);
}

std::size_t StageHarness::run_source(std::size_t max_calls) {
  if (!spec_.is_source()) throw UsageError("StageHarness::run_source: " + spec_.type() + " has inputs");
  if (!configured_) configure();
  std::size_t calls = 0;
  while (calls < max_calls && !ended_) {
    ++calls;
    if (call_process({}) == Flow::kEndOfStream) ended_ = true;
  }
  return calls;
}

Flow StageHarness::call_process(const std::vector<const Packet*>& packets) {
  Inputs in(spec_, packets.data());
  Outputs out(spec_);
  // same_as outputs carry the type of their input's item.
  std::vector<std::string> types;
  for (const PortSpec& o : spec_.outputs()) {
    std::string type = o.type;
    if (!o.same_as.empty()) {
      const int i = spec_.input_index(o.same_as);
      if (i >= 0 && packets[static_cast<std::size_t>(i)] != nullptr)
        type = std::string(packets[static_cast<std::size_t>(i)]->type);
    }
    types.push_back(type);
  }
  out.set_resolved_types(std::move(types));
  const Flow flow = stage_->process(in, out);
  collect(out);
  return flow;
}

StageHarness& StageHarness::finish() {
  if (!configured_) configure();
  if (finished_) return *this;
  finished_ = true;
  Outputs out(spec_);
  std::vector<std::string> types;
  for (const PortSpec& o : spec_.outputs()) types.push_back(o.same_as.empty() ? o.type : std::string(kAnyType));
  out.set_resolved_types(std::move(types));
  stage_->finish(out);
  collect(out);
  return *this;
}

void StageHarness::collect(Outputs& outputs) {
  for (std::size_t o = 0; o < outputs.port_count(); ++o)
    for (Packet& p : outputs.emitted(o)) emitted_[o].push_back(std::move(p));
}

const std::vector<Packet>& StageHarness::packets(const std::string& port) const {
  const int i = spec_.output_index(port);
  if (i < 0) throw UsageError("StageHarness: stage " + spec_.type() + " has no output '" + port + "'");
  return emitted_[static_cast<std::size_t>(i)];
}

std::optional<double> StageHarness::metric(const std::string& name) const {
  auto it = metrics_.find(name);
  if (it == metrics_.end()) return std::nullopt;
  if (const double* d = std::get_if<double>(&it->second)) return *d;
  return std::nullopt;
}

std::optional<std::string> StageHarness::text_metric(const std::string& name) const {
  auto it = metrics_.find(name);
  if (it == metrics_.end()) return std::nullopt;
  if (const std::string* s = std::get_if<std::string>(&it->second)) return *s;
  return std::nullopt;
}

fs::path StageHarness::artifact(const std::string& file_name) const { return artifacts_ / file_name; }

void StageHarness::type_error(const std::string& port, std::string_view wanted, std::string_view got) const {
  throw UsageError("StageHarness: output '" + port + "' of " + spec_.type() + " carries " + std::string(got) +
                   ", not " + std::string(wanted));
}

}  // namespace mspipe::testing
