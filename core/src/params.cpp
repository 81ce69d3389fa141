#include "mspipe/params.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "mspipe/error.hpp"

namespace mspipe {

const char* to_string(ParamType type) {
  switch (type) {
    case ParamType::kBool:
      return "bool";
    case ParamType::kInt:
      return "int";
    case ParamType::kReal:
      return "real";
    case ParamType::kString:
      return "string";
    case ParamType::kPath:
      return "path";
    case ParamType::kIntList:
      return "int[]";
    case ParamType::kRealList:
      return "real[]";
    case ParamType::kStringList:
      return "string[]";
    case ParamType::kArtifact:
      return "artifact";
  }
  return "?";
}

namespace {

std::string format_number(double v) {
  std::ostringstream os;
  os.precision(15);
  os << v;
  std::string s = os.str();
  return s;
}

std::string quote_if_needed(const std::string& s) {
  bool plain = !s.empty();
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' || c == '/')) plain = false;
  if (plain) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

template <class T, class F>
std::string format_list(const std::vector<T>& v, F f) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) out += ", ";
    out += f(v[i]);
  }
  return out + "]";
}

}  // namespace

std::optional<ParamValue> parse_param_scalar(ParamType type, const std::string& text, std::string* wanted) {
  auto refuse = [&](const char* what) -> std::optional<ParamValue> {
    if (wanted) *wanted = what;
    return std::nullopt;
  };
  switch (type) {
    case ParamType::kBool: {
      std::string t = text;
      std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
      if (t == "true" || t == "yes" || t == "on") return ParamValue{true};
      if (t == "false" || t == "no" || t == "off") return ParamValue{false};
      return refuse("true or false");
    }
    case ParamType::kInt: {
      errno = 0;
      char* end = nullptr;
      const long long v = std::strtoll(text.c_str(), &end, 10);
      if (text.empty() || *end != '\0' || errno == ERANGE) return refuse("an integer");
      return ParamValue{static_cast<std::int64_t>(v)};
    }
    case ParamType::kReal: {
      errno = 0;
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
        return refuse("a number");  // "nan" is not one either
      return ParamValue{v};
    }
    case ParamType::kString:
    case ParamType::kPath:
    case ParamType::kArtifact:
      // Built in place: GCC 12 warns falsely (-Wfree-nonheap-object) on a moved temporary here.
      return std::optional<ParamValue>(std::in_place, std::in_place_type<std::string>, text);
    default:
      return refuse(to_string(type));
  }
}

std::string format_value(const ParamValue& value) {
  struct Visitor {
    std::string operator()(std::monostate) const { return "(unset)"; }
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(double d) const { return format_number(d); }
    std::string operator()(const std::string& s) const { return quote_if_needed(s); }
    std::string operator()(const std::vector<std::int64_t>& v) const {
      return format_list(v, [](std::int64_t i) { return std::to_string(i); });
    }
    std::string operator()(const std::vector<double>& v) const { return format_list(v, format_number); }
    std::string operator()(const std::vector<std::string>& v) const { return format_list(v, quote_if_needed); }
  };
  return std::visit(Visitor{}, value);
}

// --- ParamSpec ----------------------------------------------------------------

ParamSpec::ParamSpec(std::string name, ParamType type, ParamValue default_value)
    : name_(std::move(name)), type_(type), default_(std::move(default_value)) {}

ParamSpec ParamSpec::flag(std::string name, bool d) { return ParamSpec(std::move(name), ParamType::kBool, d); }
ParamSpec ParamSpec::integer(std::string name, std::int64_t d) {
  return ParamSpec(std::move(name), ParamType::kInt, d);
}
ParamSpec ParamSpec::integer(std::string name) { return ParamSpec(std::move(name), ParamType::kInt, {}); }
ParamSpec ParamSpec::real(std::string name, double d) { return ParamSpec(std::move(name), ParamType::kReal, d); }
ParamSpec ParamSpec::real(std::string name) { return ParamSpec(std::move(name), ParamType::kReal, {}); }
ParamSpec ParamSpec::text(std::string name, std::string d) {
  return ParamSpec(std::move(name), ParamType::kString, std::move(d));
}
ParamSpec ParamSpec::text(std::string name) { return ParamSpec(std::move(name), ParamType::kString, {}); }
ParamSpec ParamSpec::path(std::string name, std::string d) {
  return ParamSpec(std::move(name), ParamType::kPath, std::move(d));
}
ParamSpec ParamSpec::path(std::string name) { return ParamSpec(std::move(name), ParamType::kPath, {}); }
ParamSpec ParamSpec::artifact(std::string name, std::string d) {
  return ParamSpec(std::move(name), ParamType::kArtifact, std::move(d));
}
ParamSpec ParamSpec::integers(std::string name, std::vector<std::int64_t> d) {
  return ParamSpec(std::move(name), ParamType::kIntList, std::move(d));
}
ParamSpec ParamSpec::reals(std::string name, std::vector<double> d) {
  return ParamSpec(std::move(name), ParamType::kRealList, std::move(d));
}
ParamSpec ParamSpec::texts(std::string name, std::vector<std::string> d) {
  return ParamSpec(std::move(name), ParamType::kStringList, std::move(d));
}

ParamSpec& ParamSpec::help(std::string text) {
  help_ = std::move(text);
  return *this;
}
ParamSpec& ParamSpec::unit(std::string unit) {
  unit_ = std::move(unit);
  return *this;
}
ParamSpec& ParamSpec::range(double lo, double hi) {
  min_ = lo;
  max_ = hi;
  min_exclusive_ = false;
  return *this;
}
ParamSpec& ParamSpec::min(double lo) {
  min_ = lo;
  min_exclusive_ = false;
  return *this;
}
ParamSpec& ParamSpec::max(double hi) {
  max_ = hi;
  return *this;
}
ParamSpec& ParamSpec::greater_than(double bound) {
  min_ = bound;
  min_exclusive_ = true;
  return *this;
}
ParamSpec& ParamSpec::one_of(std::vector<std::string> allowed) {
  allowed_ = std::move(allowed);
  return *this;
}
ParamSpec& ParamSpec::length(std::size_t lo, std::size_t hi) {
  min_length_ = lo;
  max_length_ = hi;
  return *this;
}
ParamSpec& ParamSpec::optional() {
  optional_ = true;
  return *this;
}

ParamSpec& ParamSpec::selects_extensions(std::string kind) {
  if (type_ != ParamType::kStringList)
    throw UsageError("parameter '" + name_ + "': selects_extensions needs a string list (ParamSpec::texts)");
  extension_kind_ = std::move(kind);
  extension_settings_only_ = false;
  return *this;
}

ParamSpec& ParamSpec::sets_extensions(std::string kind) {
  selects_extensions(std::move(kind));
  extension_settings_only_ = true;
  return *this;
}

std::string ParamSpec::constraint_text() const {
  std::string out;
  if (min_ && max_) {
    out = (min_exclusive_ ? "(" : "[") + format_number(*min_) + ", " + format_number(*max_) + "]";
  } else if (min_) {
    out = (min_exclusive_ ? "> " : ">= ") + format_number(*min_);
  } else if (max_) {
    out = "<= " + format_number(*max_);
  }
  if (!allowed_.empty()) {
    out += out.empty() ? "" : "; ";
    out += "one of: ";
    for (std::size_t i = 0; i < allowed_.size(); ++i) out += (i ? ", " : "") + allowed_[i];
  }
  if (min_length_ > 0 || max_length_ != static_cast<std::size_t>(-1)) {
    out += out.empty() ? "" : "; ";
    if (min_length_ == max_length_)
      out += std::to_string(min_length_) + " elements";
    else if (max_length_ == static_cast<std::size_t>(-1))
      out += "at least " + std::to_string(min_length_) + " elements";
    else
      out += std::to_string(min_length_) + " to " + std::to_string(max_length_) + " elements";
  }
  return out;
}

namespace {

bool type_matches(ParamType type, const ParamValue& v) {
  switch (type) {
    case ParamType::kBool:
      return std::holds_alternative<bool>(v);
    case ParamType::kInt:
      return std::holds_alternative<std::int64_t>(v);
    case ParamType::kReal:
      return std::holds_alternative<double>(v);
    case ParamType::kString:
    case ParamType::kPath:
    case ParamType::kArtifact:
      return std::holds_alternative<std::string>(v);
    case ParamType::kIntList:
      return std::holds_alternative<std::vector<std::int64_t>>(v);
    case ParamType::kRealList:
      return std::holds_alternative<std::vector<double>>(v);
    case ParamType::kStringList:
      return std::holds_alternative<std::vector<std::string>>(v);
  }
  return false;
}

}  // namespace

std::optional<std::string> ParamSpec::check_element(const ParamValue& value) const {
  const std::string prefix = "parameter '" + name_ + "' = ";
  auto check_number = [&](double x, const std::string& shown) -> std::optional<std::string> {
    if (std::isnan(x)) return prefix + shown + " is not a number";
    if (min_) {
      if (min_exclusive_ && !(x > *min_)) return prefix + shown + " must be greater than " + format_number(*min_);
      if (!min_exclusive_ && x < *min_) return prefix + shown + " is below the minimum " + format_number(*min_);
    }
    if (max_ && x > *max_) return prefix + shown + " is above the maximum " + format_number(*max_);
    return std::nullopt;
  };
  if (auto i = std::get_if<std::int64_t>(&value)) return check_number(static_cast<double>(*i), std::to_string(*i));
  if (auto d = std::get_if<double>(&value)) return check_number(*d, format_number(*d));
  if (auto s = std::get_if<std::string>(&value)) {
    if (type_ == ParamType::kArtifact && !s->empty()) {
      // The contract: artifacts stay inside --out.
      const std::filesystem::path name = std::filesystem::path(*s).lexically_normal();
      if (name.is_absolute() || *name.begin() == "..")
        return prefix + quote_if_needed(*s) +
               " is not inside the run's output folder (--out): give a relative name without '..'";
    }
    if (allowed_.empty() || std::find(allowed_.begin(), allowed_.end(), *s) != allowed_.end()) return std::nullopt;
    std::string list;
    for (std::size_t i = 0; i < allowed_.size(); ++i) list += (i ? ", " : "") + allowed_[i];
    return prefix + quote_if_needed(*s) + " is not one of: " + list;
  }
  return std::nullopt;
}

std::optional<std::string> ParamSpec::check(const ParamValue& value) const {
  if (std::holds_alternative<std::monostate>(value)) {
    if (required()) return "parameter '" + name_ + "' is required";
    return std::nullopt;
  }
  if (!type_matches(type_, value))
    return "parameter '" + name_ + "' must be of type " + to_string(type_) + ", got " + format_value(value);
  auto check_list = [&](const auto& list) -> std::optional<std::string> {
    if (list.size() < min_length_ || list.size() > max_length_)
      return "parameter '" + name_ + "' = " + format_value(value) + " has " + std::to_string(list.size()) +
             " elements, expected " + constraint_text();
    for (const auto& x : list)
      if (auto e = check_element(ParamValue{x})) return e;
    return std::nullopt;
  };
  if (auto v = std::get_if<std::vector<std::int64_t>>(&value)) return check_list(*v);
  if (auto v = std::get_if<std::vector<double>>(&value)) return check_list(*v);
  if (auto v = std::get_if<std::vector<std::string>>(&value)) return check_list(*v);
  return check_element(value);
}

// --- Params -------------------------------------------------------------------

Params::Params(const std::vector<ParamSpec>& schema) {
  for (const auto& p : schema) values_[p.name()] = p.default_value();
}

void Params::set(const std::string& name, ParamValue value) { values_[name] = std::move(value); }

bool Params::has(const std::string& name) const {
  auto it = values_.find(name);
  return it != values_.end() && !std::holds_alternative<std::monostate>(it->second);
}

const ParamValue& Params::at(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) throw UsageError("no parameter '" + name + "' (is it declared in spec()?)");
  if (std::holds_alternative<std::monostate>(it->second))
    throw UsageError("parameter '" + name + "' is not set (an optional parameter: check has() first)");
  return it->second;
}

namespace {
template <class T>
const T& get_as(const ParamValue& v, const std::string& name, const char* wanted) {
  if (auto p = std::get_if<T>(&v)) return *p;
  throw UsageError("parameter '" + name + "' read as " + wanted + " but holds " + format_value(v));
}
}  // namespace

bool Params::flag(const std::string& name) const { return get_as<bool>(at(name), name, "bool"); }
std::int64_t Params::integer(const std::string& name) const { return get_as<std::int64_t>(at(name), name, "int"); }
double Params::real(const std::string& name) const {
  const ParamValue& v = at(name);
  if (auto i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
  return get_as<double>(v, name, "real");
}
const std::string& Params::text(const std::string& name) const { return get_as<std::string>(at(name), name, "string"); }
const std::string& Params::path(const std::string& name) const { return get_as<std::string>(at(name), name, "path"); }
const std::vector<std::int64_t>& Params::integers(const std::string& name) const {
  return get_as<std::vector<std::int64_t>>(at(name), name, "int[]");
}
const std::vector<double>& Params::reals(const std::string& name) const {
  return get_as<std::vector<double>>(at(name), name, "real[]");
}
const std::vector<std::string>& Params::texts(const std::string& name) const {
  return get_as<std::vector<std::string>>(at(name), name, "string[]");
}

std::vector<std::string> validate_params(const std::vector<ParamSpec>& schema, const Params& params) {
  std::vector<std::string> problems;
  for (const auto& entry : params.values()) {
    const std::string& name = entry.first;  // not a structured binding: C++17 lambdas cannot capture those (clang)
    if (std::none_of(schema.begin(), schema.end(), [&](const ParamSpec& p) { return p.name() == name; }))
      problems.push_back("unknown parameter '" + name + "'");
  }
  for (const auto& spec : schema) {
    auto it = params.values().find(spec.name());
    ParamValue v = it == params.values().end() ? ParamValue{} : it->second;
    if (auto e = spec.check(v)) problems.push_back(*e);
  }
  return problems;
}

void ParamListBuilder::add(const ParamValue& element) {
  if (auto i = std::get_if<std::int64_t>(&element)) ints_.push_back(*i);
  if (auto d = std::get_if<double>(&element)) reals_.push_back(*d);
  if (auto s = std::get_if<std::string>(&element)) texts_.push_back(*s);
}

ParamValue ParamListBuilder::value(ParamType list_type) const {
  if (list_type == ParamType::kIntList) return ParamValue{ints_};
  if (list_type == ParamType::kRealList) return ParamValue{reals_};
  return ParamValue{texts_};
}

}  // namespace mspipe
