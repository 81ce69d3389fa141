#include "mspipe/stage.hpp"

#include "mspipe/plugin.hpp"

namespace mspipe {

StageSpec::StageSpec(std::string type, std::string summary) : type_(std::move(type)), summary_(std::move(summary)) {}

StageSpec& StageSpec::add_input(std::string name, std::string type, std::string help, unsigned flags) {
  inputs_.push_back(PortSpec{std::move(name), std::move(type), std::move(help), flags, {}});
  return *this;
}

StageSpec& StageSpec::add_output(std::string name, std::string type, std::string help, std::string same_as) {
  outputs_.push_back(PortSpec{std::move(name), std::move(type), std::move(help), kPortDefault, std::move(same_as)});
  return *this;
}

StageSpec& StageSpec::param(ParamSpec spec) {
  params_.push_back(std::move(spec));
  return *this;
}

StageSpec& StageSpec::description(std::string text) {
  description_ = std::move(text);
  return *this;
}

namespace {
int find_port(const std::vector<PortSpec>& ports, std::string_view name) {
  for (std::size_t i = 0; i < ports.size(); ++i)
    if (ports[i].name == name) return static_cast<int>(i);
  return -1;
}
}  // namespace

int StageSpec::input_index(std::string_view name) const { return find_port(inputs_, name); }
int StageSpec::output_index(std::string_view name) const { return find_port(outputs_, name); }

const ParamSpec* StageSpec::find_param(std::string_view name) const {
  for (const auto& p : params_)
    if (p.name() == name) return &p;
  return nullptr;
}

// --- Inputs -------------------------------------------------------------------

int Inputs::index(std::string_view port) const {
  int i = spec_->input_index(port);
  if (i < 0) throw UsageError("stage " + spec_->type() + " has no input port '" + std::string(port) + "'");
  return i;
}

double Inputs::timestamp(std::string_view port) const {
  const Packet* p = packets_[index(port)];
  return p ? p->timestamp : std::numeric_limits<double>::quiet_NaN();
}

void Inputs::type_error(std::size_t port, std::string_view wanted, std::string_view got) const {
  throw UsageError("stage " + spec_->type() + " read input '" + spec_->inputs()[port].name + "' as " +
                   std::string(wanted) + " but it carries " + std::string(got));
}

// --- Outputs ------------------------------------------------------------------

Outputs::Outputs(const StageSpec& spec) : spec_(&spec), emitted_(spec.outputs().size()) {
  for (const auto& o : spec.outputs()) resolved_.push_back(o.type);
}

int Outputs::index(std::string_view port) const {
  int i = spec_->output_index(port);
  if (i < 0) throw UsageError("stage " + spec_->type() + " has no output port '" + std::string(port) + "'");
  return i;
}

void Outputs::emit_packet(std::size_t port, Packet packet) {
  if (port >= emitted_.size())
    throw UsageError("stage " + spec_->type() + " emitted on output #" + std::to_string(port) + ", it has " +
                     std::to_string(emitted_.size()));
  const std::string& declared = resolved_[port];
  if (declared != kAnyType && packet.type != declared)
    throw UsageError("stage " + spec_->type() + " emitted " + std::string(packet.type) + " on output '" +
                     spec_->outputs()[port].name + "', declared " + declared);
  if (!packet.data)
    throw UsageError("stage " + spec_->type() + " emitted a null value on output '" + spec_->outputs()[port].name +
                     "'");
  emitted_[port].push_back(std::move(packet));
}

bool Outputs::empty() const {
  for (const auto& e : emitted_)
    if (!e.empty()) return false;
  return true;
}

void Outputs::clear() {
  for (auto& e : emitted_) e.clear();
}

// --- Stage ----------------------------------------------------------------------

StageContext::~StageContext() = default;
const ExtensionCatalog& StageContext::extensions() const { return empty_extension_catalog(); }
PluginRegistrar::~PluginRegistrar() = default;
Stage::~Stage() = default;
void Stage::configure(const Params&) {}
void Stage::finish(Outputs&) {}

StageContext& Stage::context() const {
  if (context_ == nullptr) throw UsageError("stage context used before the stage was attached to a runtime");
  return *context_;
}

}  // namespace mspipe
