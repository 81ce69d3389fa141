// Extensions: named pieces of code of a kind that one plugin offers and a
// stage of another (or the same) plugin uses, such as the dynamic-feature
// filters of slam.orb (kind "feature_filter"). The core registers them with
// the plugin's stages (MSPIPE_EXTENSION in plugin.hpp), with the same
// duplicate detection, ABI check and introspection (`mspipe plugins`,
// `mspipe inspect NAME`), and checks a pipeline's selections and settings
// of them before the run (ParamSpec::selects_extensions / sets_extensions).
//
// The core knows only what every kind shares: a name, a summary, declared
// parameters and a few properties to show. What an extension *is* (its
// interface, its factory) belongs to the kind's owner, which publishes it in
// its own installed header and reads it back from `details`; see
// mspipe/slam/feature_filter.hpp for the feature filters.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "mspipe/export.hpp"
#include "mspipe/params.hpp"

namespace mspipe {

/// The declaration of one extension.
struct ExtensionSpec {
  /// The kind, e.g. "feature_filter": [a-z0-9_], non-empty.
  std::string kind;
  /// The name a pipeline selects it by, unique within its kind: [a-z0-9_], non-empty.
  std::string name;
  /// One line for `mspipe plugins` and `mspipe inspect`.
  std::string summary;
  /// Its parameters, set in a pipeline as {NAME: {PARAM: VALUE}} or NAME.PARAM=VALUE.
  /// Names are non-empty, unique and without '.' or '='.
  std::vector<ParamSpec> params;
  /// What `mspipe inspect` shows besides the parameters (key, value), e.g. {"evidence", "semantic"}.
  std::vector<std::pair<std::string, std::string>> properties;
  /// The version of the kind's interface the extension was built against:
  /// the kind's owner refuses one it does not know (the core cannot tell).
  std::uint32_t interface_version = 0;
  /// The kind's own declaration (for a feature filter, a FeatureFilterInfo),
  /// made by the extension's code; only the kind's owner reads it.
  std::shared_ptr<const void> details;
};

/// A function returning an extension's declaration; called once, when the plugin is loaded.
using ExtensionSpecFn = ExtensionSpec (*)();

/// Where a stage finds the extensions of the loaded plugins
/// (StageContext::extensions(); the Registry is one).
class MSPIPE_API ExtensionCatalog {
 public:
  virtual ~ExtensionCatalog();
  /// The extension `name` of `kind`, or nullptr.
  virtual const ExtensionSpec* find_extension(const std::string& kind, const std::string& name) const = 0;
  /// Every name of `kind`, sorted.
  virtual std::vector<std::string> extension_names(const std::string& kind) const = 0;
  /// The file that registered it ("(built-in)" for in-process ones), or "" when unknown.
  virtual std::string extension_origin(const std::string& kind, const std::string& name) const;
};

/// A catalog with nothing in it (a stage run without a registry).
MSPIPE_API const ExtensionCatalog& empty_extension_catalog();

/// How a kind is named in messages: "feature_filter" -> "feature filter".
MSPIPE_API std::string extension_noun(const std::string& kind);

/// What is wrong with a declaration, or "" (checked when it is registered).
MSPIPE_API std::string extension_spec_problem(const ExtensionSpec& spec);

// --- selecting and setting extensions -------------------------------------------

/// One extension chosen by a pipeline, with its parameters (defaults filled in).
struct ExtensionSelection {
  std::string name;
  Params params;
};

/// The parameter names a stage selects and sets a kind with, for messages
/// (slam.orb: "filters" and "filter_params").
struct ExtensionParamNames {
  std::string names = "extensions";
  std::string settings = "extension_params";
};

/// The names of a selection: each element may itself be a comma-separated
/// list ("epipolar,semantic", as a `${filters}` argument expands); blanks are
/// trimmed; "none" (alone) or an empty list selects nothing. Throws
/// ConfigError "NAMES: ..." for an unknown name (listing the registered ones,
/// with a suggestion), a repeated name or "none" mixed with others.
MSPIPE_API std::vector<std::string> parse_extension_names(const ExtensionCatalog& catalog, const std::string& kind,
                                                          const std::vector<std::string>& names,
                                                          const ExtensionParamNames& param_names = {});

/// Resolves the selected `names` (as above) and `settings` texts
/// "NAME.PARAM=VALUE" into each selected extension's Params, checked with
/// validate_params. Values are spelt as in a pipeline: true/false/on/off,
/// numbers, text, lists as "[1, 2]" or "1,2". A setting of a registered
/// extension that is not selected is checked and ignored (so a pipeline can
/// keep its tuning while the selection is switched). Throws ConfigError
/// listing every problem, each naming the text ("SETTINGS 'TEXT': ..."): no
/// '=' or '.', unknown extension or parameter (with the valid names), a value
/// of the wrong type or out of bounds, a parameter set twice.
MSPIPE_API std::vector<ExtensionSelection> parse_extension_settings(const ExtensionCatalog& catalog,
                                                                    const std::string& kind,
                                                                    const std::vector<std::string>& names,
                                                                    const std::vector<std::string>& settings,
                                                                    const ExtensionParamNames& param_names = {});

}  // namespace mspipe
