#include "dynamic/filter_catalog.hpp"

#include "dynamic/appearance_filter.hpp"
#include "dynamic/epipolar_filter.hpp"
#include "dynamic/flow_filter.hpp"
#include "dynamic/reprojection_filter.hpp"
#include "dynamic/semantic_filter.hpp"
#include "mspipe/error.hpp"
#include "mspipe/runtime/registry.hpp"

namespace mspipe::slam {

std::vector<ExtensionSpecFn> builtin_filter_extensions() {
  return {&feature_filter_extension<EpipolarFilter>, &feature_filter_extension<ReprojectionFilter>,
          &feature_filter_extension<AppearanceFilter>, &feature_filter_extension<SemanticFilter>,
          &feature_filter_extension<FlowFilter>};
}

const ExtensionCatalog& builtin_filter_catalog() {
  // Never destroyed: filters made from it may be destroyed by static destructors.
  static const Registry* const catalog = [] {
    auto* r = new Registry;
    for (const ExtensionSpecFn fn : builtin_filter_extensions()) r->add_extension(fn, "(built into the SLAM)");
    return r;
  }();
  return *catalog;
}

const FeatureFilterInfo* find_feature_filter(const std::string& name, const ExtensionCatalog& catalog) {
  const ExtensionSpec* spec = catalog.find_extension(kFeatureFilterKind, name);
  if (spec == nullptr) return nullptr;
  if (spec->interface_version != kFeatureFilterInterfaceVersion || !spec->details)
    throw PluginError("feature filter '" + name + "' (from " + catalog.extension_origin(kFeatureFilterKind, name) +
                      ") was built against version " + std::to_string(spec->interface_version) +
                      " of the feature-filter interface, but this SLAM has version " +
                      std::to_string(kFeatureFilterInterfaceVersion) + ": rebuild its plugin against this mspipe");
  return static_cast<const FeatureFilterInfo*>(spec->details.get());
}

std::vector<ExtensionSelection> parse_feature_filter_params(const std::vector<std::string>& filters,
                                                            const std::vector<std::string>& filter_params,
                                                            const ExtensionCatalog& catalog) {
  return parse_extension_settings(catalog, kFeatureFilterKind, filters, filter_params, kFilterParamNames);
}

std::unique_ptr<FeatureFilter> make_feature_filter(const std::string& name, const Params& params,
                                                   const ExtensionCatalog& catalog) {
  // An unknown name is refused by the shared parser (with "did you mean" and the registered names).
  parse_extension_names(catalog, kFeatureFilterKind, {name}, kFilterParamNames);
  const FeatureFilterInfo* info = find_feature_filter(name, catalog);
  if (info == nullptr) throw ConfigError("no feature filter is named '" + name + "'");  // "", "none"
  const std::vector<std::string> problems = validate_params(info->params, params);
  if (!problems.empty()) {
    std::string message = "feature filter '" + name + "': ";
    for (std::size_t i = 0; i < problems.size(); ++i) message += (i ? "; " : "") + problems[i];
    throw ConfigError(message);
  }
  if (!info->make)
    throw PluginError("feature filter '" + name + "' (from " + catalog.extension_origin(kFeatureFilterKind, name) +
                      ") has no factory");
  std::unique_ptr<FeatureFilter> filter = info->make(params);
  if (!filter)
    throw Error("feature filter '" + name + "' (from " + catalog.extension_origin(kFeatureFilterKind, name) +
                ") made no filter");
  return filter;
}

}  // namespace mspipe::slam
