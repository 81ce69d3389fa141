// Parameter schemas and values. A stage declares each parameter once (name,
// type, default, bounds or allowed values, unit, help); the runtime converts
// and checks pipeline values against it before any stage code runs, so a
// stage's configure() only ever sees valid values.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "mspipe/export.hpp"

namespace mspipe {

enum class ParamType { kBool, kInt, kReal, kString, kPath, kIntList, kRealList, kStringList, kArtifact };

/// "bool", "int", "real", "string", "path", "int[]", "real[]", "string[]", "artifact".
MSPIPE_API const char* to_string(ParamType type);

using ParamValue = std::variant<std::monostate, bool, std::int64_t, double, std::string, std::vector<std::int64_t>,
                                std::vector<double>, std::vector<std::string>>;

/// The value as a pipeline file would spell it, e.g. `[1, 2]`, `true`, `"a b"`.
MSPIPE_API std::string format_value(const ParamValue& value);

/// The one reading of a scalar parameter's text, wherever it comes from (a
/// pipeline's YAML scalar, `--set`, a filter's `NAME.PARAM=VALUE`, a
/// procedure file): a bool is true/false/yes/no/on/off in any case (not 1/0);
/// an int is the whole text in base 10 within 64 bits; a real is the whole
/// text and finite ('nan' and 'inf' are refused: no bound can hold them).
/// String, path and artifact take the text as it is (a path is resolved by
/// the caller). Lists are not scalars: nullopt. On failure `wanted` (when
/// given) says what the type takes: "true or false", "an integer", "a number".
MSPIPE_API std::optional<ParamValue> parse_param_scalar(ParamType type, const std::string& text,
                                                        std::string* wanted = nullptr);

/// One declared parameter. Build with the named constructors and chain the
/// refinements:  ParamSpec::real("rate_hz", 30).greater_than(0).unit("Hz").help("...")
class MSPIPE_API ParamSpec {
 public:
  static ParamSpec flag(std::string name, bool default_value);
  static ParamSpec integer(std::string name, std::int64_t default_value);
  static ParamSpec integer(std::string name);  ///< required
  static ParamSpec real(std::string name, double default_value);
  static ParamSpec real(std::string name);  ///< required
  static ParamSpec text(std::string name, std::string default_value);
  static ParamSpec text(std::string name);  ///< required
  /// A file or folder; relative values resolve against the pipeline's folder.
  static ParamSpec path(std::string name, std::string default_value);
  static ParamSpec path(std::string name);  ///< required
  /// The name of a file or folder the stage writes inside the run's output
  /// folder (--out): relative, without "..", not resolved against the
  /// pipeline's folder. Checked with the pipeline (FILE:LINE:COL), so a name
  /// that would write outside --out never reaches a run. Read with Params::text().
  static ParamSpec artifact(std::string name, std::string default_value);
  static ParamSpec integers(std::string name, std::vector<std::int64_t> default_value);
  static ParamSpec reals(std::string name, std::vector<double> default_value);
  static ParamSpec texts(std::string name, std::vector<std::string> default_value);

  ParamSpec& help(std::string text);
  ParamSpec& unit(std::string unit);
  /// Inclusive bounds (each element of a list).
  ParamSpec& range(double min, double max);
  ParamSpec& min(double min);
  ParamSpec& max(double max);
  /// Exclusive lower bound, for values that must be strictly positive and alike.
  ParamSpec& greater_than(double bound);
  /// Allowed values of a string (or each element of a string list).
  ParamSpec& one_of(std::vector<std::string> allowed);
  /// Allowed number of elements of a list.
  ParamSpec& length(std::size_t min, std::size_t max);
  /// The parameter may be left out, with no default (check Params::has()).
  ParamSpec& optional();
  /// A string list that selects extensions of `kind` (extension.hpp; e.g.
  /// "feature_filter", the SLAM's dynamic-feature filters), checked with the
  /// pipeline against what the plugins registered: names, or a map NAME: {PARAM: VALUE, ...}
  /// checked against each extension's declared parameters, every problem at
  /// its FILE:LINE:COL. The stage reads the names first, then one
  /// "NAME.PARAM=VALUE" element for each setting of the map.
  ParamSpec& selects_extensions(std::string kind);
  /// A string list of "NAME.PARAM=VALUE" settings for extensions of `kind`,
  /// checked with the pipeline like the map form above.
  ParamSpec& sets_extensions(std::string kind);

  const std::string& name() const { return name_; }
  ParamType type() const { return type_; }
  const ParamValue& default_value() const { return default_; }
  bool has_default() const { return !std::holds_alternative<std::monostate>(default_); }
  bool required() const { return !has_default() && !optional_; }
  const std::string& help_text() const { return help_; }
  const std::string& unit_text() const { return unit_; }
  const std::optional<double>& min_value() const { return min_; }
  const std::optional<double>& max_value() const { return max_; }
  bool min_exclusive() const { return min_exclusive_; }
  const std::vector<std::string>& allowed() const { return allowed_; }
  std::size_t min_length() const { return min_length_; }
  std::size_t max_length() const { return max_length_; }
  /// The extension kind selected or set (selects_extensions, sets_extensions), or "".
  const std::string& extension_kind() const { return extension_kind_; }
  /// Whether the list holds settings only (sets_extensions), not names.
  bool extension_settings_only() const { return extension_settings_only_; }
  /// Human-readable constraint, e.g. "[0, 1]", "> 0", "one of: a, b", or "".
  std::string constraint_text() const;

  /// Checks a value of the right type against the bounds. Returns the violation,
  /// naming the parameter, the value and the bound, or nothing when it is valid.
  std::optional<std::string> check(const ParamValue& value) const;
  /// Checks one element (a scalar) against the bounds and allowed values; for
  /// lists, each element is checked this way and the length by check().
  std::optional<std::string> check_element(const ParamValue& scalar) const;

 private:
  ParamSpec(std::string name, ParamType type, ParamValue default_value);
  std::string name_;
  ParamType type_;
  ParamValue default_;
  std::string help_;
  std::string unit_;
  std::optional<double> min_;
  std::optional<double> max_;
  bool min_exclusive_ = false;
  std::vector<std::string> allowed_;
  std::size_t min_length_ = 0;
  std::size_t max_length_ = static_cast<std::size_t>(-1);
  bool optional_ = false;
  std::string extension_kind_;
  bool extension_settings_only_ = false;
};

/// The parameter values a stage is configured with: every declared parameter,
/// defaults filled in. Accessors throw UsageError on an undeclared name or a
/// type that does not match the declaration (a bug in the stage).
class MSPIPE_API Params {
 public:
  Params() = default;
  /// Every parameter of the schema at its default (required ones unset).
  explicit Params(const std::vector<ParamSpec>& schema);

  void set(const std::string& name, ParamValue value);
  bool has(const std::string& name) const;

  bool flag(const std::string& name) const;
  std::int64_t integer(const std::string& name) const;
  double real(const std::string& name) const;  ///< also reads an int parameter
  const std::string& text(const std::string& name) const;
  const std::string& path(const std::string& name) const;
  const std::vector<std::int64_t>& integers(const std::string& name) const;
  const std::vector<double>& reals(const std::string& name) const;
  const std::vector<std::string>& texts(const std::string& name) const;

  const std::map<std::string, ParamValue>& values() const { return values_; }

 private:
  const ParamValue& at(const std::string& name) const;
  std::map<std::string, ParamValue> values_;
};

/// Every problem of `params` against `schema`: unknown names, missing required
/// values, wrong types, violated bounds. Empty when valid.
/// Collects the elements of a list parameter, parsed one by one as scalars
/// (parse_param_scalar), into the list's value.
class MSPIPE_API ParamListBuilder {
 public:
  /// An int, real or string element (anything else is ignored).
  void add(const ParamValue& element);
  /// The list of `list_type` (kIntList, kRealList or kStringList).
  ParamValue value(ParamType list_type) const;

 private:
  std::vector<std::int64_t> ints_;
  std::vector<double> reals_;
  std::vector<std::string> texts_;
};

MSPIPE_API std::vector<std::string> validate_params(const std::vector<ParamSpec>& schema, const Params& params);

}  // namespace mspipe
