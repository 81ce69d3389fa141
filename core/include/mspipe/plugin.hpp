// Plugin registration. A plugin is a shared object built with
// mspipe_add_plugin() (CMake) that exports exactly one entry, made by
// MSPIPE_PLUGIN; every stage it offers is registered with MSPIPE_STAGE in its
// own source file, and every extension (extension.hpp: a feature filter of
// slam.orb, for instance) with MSPIPE_EXTENSION or its kind's own macro
// (MSPIPE_FEATURE_FILTER).
//
//   // scale_stage.cpp
//   MSPIPE_STAGE(Scale)
//   // plugin.cpp (once per plugin)
//   MSPIPE_PLUGIN("example", "1.0.0")
//
// Loading reads only the declarations (each class's static spec(), each
// extension's spec function); nothing is constructed until a pipeline runs.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <boost/dll/alias.hpp>

#include "mspipe/export.hpp"
#include "mspipe/extension.hpp"
#include "mspipe/stage.hpp"
#include "mspipe/version.hpp"

namespace mspipe {

using StageSpecFn = StageSpec (*)();
using StageFactoryFn = std::unique_ptr<Stage> (*)();

/// Receives a plugin's stage types and extensions.
class MSPIPE_API PluginRegistrar {
 public:
  virtual ~PluginRegistrar();
  virtual void add(StageSpecFn spec, StageFactoryFn factory) = 0;
  virtual void add_extension(ExtensionSpecFn spec) = 0;
};

/// What a plugin's entry returns. `abi_version` is the first member and its
/// layout never changes, so a core can read it from a plugin of any version
/// and refuse a mismatch before touching anything else.
struct PluginEntry {
  std::uint32_t abi_version;
  const char* name;
  const char* version;
  const char* build_fingerprint;
  void (*register_all)(PluginRegistrar& registrar);  ///< its stages, then its extensions
};

/// The alias name every plugin exports.
inline constexpr const char* kPluginEntrySymbol = "mspipe_plugin_entry";

namespace detail {

struct StageRegistration {
  StageSpecFn spec;
  StageFactoryFn factory;
};

// Hidden: every plugin has its own list, even when several are loaded.
MSPIPE_LOCAL inline std::vector<StageRegistration>& plugin_stage_list() {
  static std::vector<StageRegistration> list;
  return list;
}

MSPIPE_LOCAL inline std::vector<ExtensionSpecFn>& plugin_extension_list() {
  static std::vector<ExtensionSpecFn> list;
  return list;
}

struct MSPIPE_LOCAL StageListAppender {
  StageListAppender(StageSpecFn spec, StageFactoryFn factory) { plugin_stage_list().push_back({spec, factory}); }
};

MSPIPE_LOCAL inline void register_plugin_features(PluginRegistrar& registrar) {
  for (const StageRegistration& r : plugin_stage_list()) registrar.add(r.spec, r.factory);
  for (const ExtensionSpecFn fn : plugin_extension_list()) registrar.add_extension(fn);
}

template <class S>
std::unique_ptr<Stage> make_stage() {
  return std::make_unique<S>();
}

}  // namespace detail

/// Lists extensions with this plugin from code (a plugin whose extensions a
/// library function enumerates); MSPIPE_EXTENSION is the one-line form.
struct MSPIPE_LOCAL ExtensionListAppender {
  explicit ExtensionListAppender(ExtensionSpecFn spec) { detail::plugin_extension_list().push_back(spec); }
  explicit ExtensionListAppender(const std::vector<ExtensionSpecFn>& specs) {
    for (const ExtensionSpecFn spec : specs) detail::plugin_extension_list().push_back(spec);
  }
};

}  // namespace mspipe

#define MSPIPE_CAT_(a, b) a##b
#define MSPIPE_CAT(a, b) MSPIPE_CAT_(a, b)

/// Registers stage class CLASS (which has `static StageSpec spec()`) with this plugin.
#define MSPIPE_STAGE(CLASS)                                                               \
  namespace {                                                                             \
  const ::mspipe::detail::StageListAppender MSPIPE_CAT(mspipe_stage_appender_, __LINE__){ \
      &CLASS::spec, &::mspipe::detail::make_stage<CLASS>};                                \
  }

/// Registers the extension whose declaration FN (an ExtensionSpecFn) returns with this plugin.
#define MSPIPE_EXTENSION(FN)                                                                    \
  namespace {                                                                                   \
  const ::mspipe::ExtensionListAppender MSPIPE_CAT(mspipe_extension_appender_, __LINE__){(FN)}; \
  }

/// Defines the plugin's single exported entry. Once per plugin.
#define MSPIPE_PLUGIN(NAME, VERSION)                                                                            \
  namespace mspipe_plugin_entry_ns {                                                                            \
  static const ::mspipe::PluginEntry entry_data = {MSPIPE_ABI_VERSION, NAME, VERSION, MSPIPE_BUILD_FINGERPRINT, \
                                                   &::mspipe::detail::register_plugin_features};                \
  const ::mspipe::PluginEntry* entry() { return &entry_data; }                                                  \
  }                                                                                                             \
  BOOST_DLL_ALIAS(mspipe_plugin_entry_ns::entry, mspipe_plugin_entry)
