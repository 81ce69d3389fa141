// The stage registry: the stage types of every loaded plugin, and the only
// place that loads shared objects. Plugins are loaded with RTLD_NODELETE:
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
};

struct StageType {
  StageSpec spec;
  StageFactoryFn factory = nullptr;
  std::size_t plugin = 0;  ///< index into Registry::plugins()
};

class MSPIPE_API Registry {
 public:
  Registry();
  ~Registry();
  Registry(const Registry&) = delete;
  Registry& operator=(const Registry&) = delete;

  /// The default search folders: the plugin folder beside the executable
  /// (../lib/mspipe/plugins, the same in the build and install trees), then
  /// each folder of MSPIPE_PLUGIN_PATH.
  static std::vector<std::filesystem::path> default_search_path();

  /// Loads every plugin file (mspipe_*.so) in the folders, in order. Throws
  /// PluginError naming the file on a load failure, an ABI mismatch (both
  /// versions) or a stage type offered twice (both files). Reads declarations
  /// only: no stage is constructed.
  void load_folders(const std::vector<std::filesystem::path>& folders);
  /// Loads one plugin file.
  void load_file(const std::filesystem::path& file);
  /// Registers a stage type in-process (tests, embedding applications).
  void add(StageSpecFn spec, StageFactoryFn factory, const std::string& origin = "(built-in)");

  const StageType* find(const std::string& type) const;
  std::vector<std::string> type_names() const;  ///< sorted
  const std::vector<PluginInfo>& plugins() const { return plugins_; }

  /// A new stage of that type, holding its library loaded for as long as it lives.
  std::shared_ptr<Stage> create(const StageType& type) const;
  /// A handle that keeps the library of `type` loaded while it lives (for
  /// values made by its code that outlive the stage); null when built in.
  std::shared_ptr<const void> library_handle(const StageType& type) const;

 private:
  void add_from(std::size_t plugin, StageSpecFn spec, StageFactoryFn factory);
  std::vector<PluginInfo> plugins_;
  std::vector<std::shared_ptr<LoadedPlugin>> libraries_;  ///< parallel to plugins_ (null when built-in)
  std::map<std::string, StageType> types_;
};

}  // namespace mspipe
