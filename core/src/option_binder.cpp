#include "mspipe/option_binder.hpp"

namespace mspipe {

ParamSpec& OptionBinder::declare(ParamSpec spec) {
  if (is_reading()) {
    // A spec of the same type, so that type-checked refinements behave alike.
    scratch_ = std::move(spec);
    return scratch_;
  }
  specs_->push_back(std::move(spec));
  return specs_->back();
}

ParamSpec& OptionBinder::flag(const std::string& name, bool& member) {
  ParamSpec& spec = declare(ParamSpec::flag(name, member));
  if (is_reading()) member = params_->flag(name);
  return spec;
}

ParamSpec& OptionBinder::real(const std::string& name, double& member) {
  ParamSpec& spec = declare(ParamSpec::real(name, member));
  if (is_reading()) member = params_->real(name);
  return spec;
}

ParamSpec& OptionBinder::text(const std::string& name, std::string& member) {
  ParamSpec& spec = declare(ParamSpec::text(name, member));
  if (is_reading()) member = params_->text(name);
  return spec;
}

ParamSpec& OptionBinder::path(const std::string& name, std::string& member) {
  ParamSpec& spec = declare(ParamSpec::path(name, member));
  if (is_reading()) member = params_->path(name);
  return spec;
}

ParamSpec& OptionBinder::artifact(const std::string& name, std::string& member) {
  ParamSpec& spec = declare(ParamSpec::artifact(name, member));
  if (is_reading()) member = params_->text(name);
  return spec;
}

ParamSpec& OptionBinder::texts(const std::string& name, std::vector<std::string>& member) {
  ParamSpec& spec = declare(ParamSpec::texts(name, member));
  if (is_reading()) member = params_->texts(name);
  return spec;
}

ParamSpec& OptionBinder::reals(const std::string& name, std::vector<double>& member) {
  ParamSpec& spec = declare(ParamSpec::reals(name, member));
  if (is_reading()) member = params_->reals(name);
  return spec;
}

}  // namespace mspipe
