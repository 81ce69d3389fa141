// Where the SLAM finds its dynamic-feature filters: extensions of kind
// "feature_filter" (mspipe/slam/feature_filter.hpp) in an ExtensionCatalog,
// which in a run is the registry of every loaded plugin (slam.orb takes it
// from its StageContext) and in the library's own tests the built-in filters.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mspipe/extension.hpp"
#include "mspipe/slam/feature_filter.hpp"

namespace mspipe::slam {

/// The built-in filters (epipolar, reprojection, appearance, semantic), in
/// the order the SLAM plugin registers them.
std::vector<ExtensionSpecFn> builtin_filter_extensions();

/// A catalog holding the built-in filters alone.
const ExtensionCatalog& builtin_filter_catalog();

/// The names and parameters of slam.orb's `filters` and `filter_params`, for messages.
inline const ExtensionParamNames kFilterParamNames{"filters", "filter_params"};

/// The filter `name` of `catalog`, or nullptr when it has none. Throws
/// PluginError (naming the file) when the extension was built against
/// another version of the filter interface.
const FeatureFilterInfo* find_feature_filter(const std::string& name,
                                             const ExtensionCatalog& catalog = builtin_filter_catalog());

/// slam.orb's `filters` names and `filter_params` texts "name.param=value",
/// resolved with parse_extension_settings (ConfigError listing every problem).
std::vector<ExtensionSelection> parse_feature_filter_params(const std::vector<std::string>& filters,
                                                            const std::vector<std::string>& filter_params,
                                                            const ExtensionCatalog& catalog = builtin_filter_catalog());

/// Makes the filter `name` with `params` (validated first: ConfigError naming
/// the filter and each problem). Throws ConfigError for an unknown name.
std::unique_ptr<FeatureFilter> make_feature_filter(const std::string& name, const Params& params,
                                                   const ExtensionCatalog& catalog = builtin_filter_catalog());

}  // namespace mspipe::slam
