// The registry: the stage types and extensions of every loaded plugin, and
// the only place that loads shared objects. Plugins are loaded with RTLD_NODELETE:
// their code stays mapped until the process exits, so nothing a plugin made
// (a stage, a packet, a static singleton of a library it uses) can outlive it.
// Each stage instance still holds its library, so the handles stay counted.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "mspipe/export.hpp"
#include "mspipe/extension.hpp"
#include "mspipe/plugin.hpp"
#include "mspipe/stage.hpp"

namespace mspipe {

struct LoadedPlugin;  // a loaded shared object (defined in registry.cpp)

struct PluginInfo {
  std::filesystem::path file;  ///< "(built-in)" for in-process registrations
  std::string name;
  std::string version;
  std::string build_fingerprint;
  std::uint32_t abi_version = 0;
  std::vector<std::string> stage_types;
  std::vector<std::pair<std::string, std::string>> extensions;  ///< (kind, name), as registered
};

struct StageType {
  StageSpec spec;
  StageFactoryFn factory = nullptr;
  std::size_t plugin = 0;  ///< index into Registry::plugins()
};

struct ExtensionType {
  ExtensionSpec spec;
  std::size_t plugin = 0;  ///< index into Registry::plugins()
};

class MSPIPE_API Registry final : public ExtensionCatalog {
 public:
  Registry();
  ~Registry() override;
  Registry(const Registry&) = delete;
  Registry& operator=(const Registry&) = delete;

  /// The default search folders: the plugin folder beside the executable
  /// (../lib/mspipe/plugins, the same in the build and install trees), then
  /// each folder of MSPIPE_PLUGIN_PATH.
  static std::vector<std::filesystem::path> default_search_path();

  /// Loads every plugin file (mspipe_*.so) in the folders, in order. Throws
  /// PluginError naming the file on a load failure, an ABI mismatch (both
  /// versions), a stage type or an extension (kind and name) offered twice
  /// (both files) or an invalid declaration. Reads declarations only: no stage
  /// is constructed.
  void load_folders(const std::vector<std::filesystem::path>& folders);
  /// Loads one plugin file.
  void load_file(const std::filesystem::path& file);
  /// Registers a stage type in-process (tests, embedding applications).
  void add(StageSpecFn spec, StageFactoryFn factory, const std::string& origin = "(built-in)");

  /// Registers an extension in-process (tests, embedding applications); the
  /// same checks as a plugin's (PluginError, PluginConflictError).
  void add_extension(ExtensionSpecFn spec, const std::string& origin = "(built-in)");

  const StageType* find(const std::string& type) const;
  std::vector<std::string> type_names() const;  ///< sorted
  const std::vector<PluginInfo>& plugins() const { return plugins_; }

  // --- ExtensionCatalog ---
  const ExtensionSpec* find_extension(const std::string& kind, const std::string& name) const override;
  std::vector<std::string> extension_names(const std::string& kind) const override;
  std::string extension_origin(const std::string& kind, const std::string& name) const override;
  /// Every extension, ordered by kind then name.
  std::vector<const ExtensionType*> extensions() const;

  /// A new stage of that type, holding its library loaded for as long as it lives.
  std::shared_ptr<Stage> create(const StageType& type) const;
  /// A handle that keeps the library of `type` loaded while it lives (for
  /// values made by its code that outlive the stage); null when built in.
  std::shared_ptr<const void> library_handle(const StageType& type) const;

 private:
  std::size_t builtin_origin(const std::string& origin);
  void add_from(std::size_t plugin, StageSpecFn spec, StageFactoryFn factory);
  void add_extension_from(std::size_t plugin, ExtensionSpecFn spec);
  std::vector<PluginInfo> plugins_;
  std::vector<std::shared_ptr<LoadedPlugin>> libraries_;  ///< parallel to plugins_ (null when built-in)
  std::map<std::string, StageType> types_;
  std::map<std::pair<std::string, std::string>, ExtensionType> extensions_;  ///< by (kind, name)
};

}  // namespace mspipe
