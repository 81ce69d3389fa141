// Binding a stage's parameters to the members of an options struct, once.
// A stage whose configuration is a plain options struct (with defaults and
// validate(), as Ceres' solver options) writes one function that names each
// parameter beside the member it sets:
//
//   void bind(mspipe::OptionBinder& b, TrackerOptions& o) {
//     b.integer("features", o.num_features).range(50, 20000).help("ORB features per image");
//     b.real("scale_factor", o.scale_factor).greater_than(1).max(2);
//   }
//
// spec() calls it declaring, on a default-constructed struct: each ParamSpec
// takes its default from the member. configure() calls it reading, on the
// struct it fills: each member takes the parameter's value. So the spec, the
// defaults and the configuration cannot drift apart.
#pragma once

#include <cstdint>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "mspipe/error.hpp"
#include "mspipe/export.hpp"
#include "mspipe/params.hpp"

namespace mspipe {

class MSPIPE_API OptionBinder {
 public:
  /// Appends a ParamSpec for every bound member to `specs`, its default the member's value.
  static OptionBinder declaring(std::vector<ParamSpec>& specs) { return OptionBinder(&specs, nullptr); }
  /// Sets every bound member from `params` (already checked against the declared specs).
  static OptionBinder reading(const Params& params) { return OptionBinder(nullptr, &params); }

  bool is_reading() const { return params_ != nullptr; }

  // Each returns the declared spec to refine (bounds, unit, help); while
  // reading, a scratch spec of the same type whose refinements go nowhere.
  // The reference is valid until the next binding.
  ParamSpec& flag(const std::string& name, bool& member);
  ParamSpec& real(const std::string& name, double& member);
  ParamSpec& text(const std::string& name, std::string& member);
  ParamSpec& path(const std::string& name, std::string& member);
  ParamSpec& artifact(const std::string& name, std::string& member);
  ParamSpec& texts(const std::string& name, std::vector<std::string>& member);
  ParamSpec& reals(const std::string& name, std::vector<double>& member);
  /// Any integer member (int, std::uint64_t, ...): declared and read as a 64-bit integer.
  template <class Int, class = std::enable_if_t<std::is_integral_v<Int> && !std::is_same_v<Int, bool>>>
  ParamSpec& integer(const std::string& name, Int& member) {
    ParamSpec& spec = declare(ParamSpec::integer(name, static_cast<std::int64_t>(member)));
    if (is_reading()) member = static_cast<Int>(params_->integer(name));
    return spec;
  }
  /// An enum (or any value) spelt as one of `names` (text, value): declared
  /// with one_of; the member's default must be one of them (UsageError).
  template <class E>
  ParamSpec& choice(const std::string& name, E& member, const std::vector<std::pair<std::string, E>>& names) {
    std::vector<std::string> spellings;
    std::string default_spelling;
    for (const auto& [spelling, value] : names) {
      spellings.push_back(spelling);
      if (value == member && default_spelling.empty()) default_spelling = spelling;
    }
    if (default_spelling.empty())
      throw UsageError("OptionBinder::choice('" + name + "'): the member's default is none of the names");
    ParamSpec& spec = declare(ParamSpec::text(name, default_spelling).one_of(spellings));
    if (is_reading()) {
      const std::string& text = params_->text(name);
      for (const auto& [spelling, value] : names)
        if (spelling == text) member = value;
    }
    return spec;
  }

 private:
  OptionBinder(std::vector<ParamSpec>* specs, const Params* params) : specs_(specs), params_(params) {}
  ParamSpec& declare(ParamSpec spec);

  std::vector<ParamSpec>* specs_;
  const Params* params_;
  ParamSpec scratch_ = ParamSpec::flag("scratch", false);
};

}  // namespace mspipe
