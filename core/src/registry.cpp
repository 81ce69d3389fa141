#include "mspipe/runtime/registry.hpp"

#include <algorithm>
#include <cstdlib>
#include <sstream>

#include <dlfcn.h>
#include <elf.h>

#include <cstdio>
#include <cstring>
#include <fstream>

#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>

#include "mspipe/error.hpp"
#include "mspipe/version.hpp"

namespace mspipe {

namespace fs = std::filesystem;

struct LoadedPlugin {
  boost::dll::shared_library library;
};

namespace {

class CollectingRegistrar : public PluginRegistrar {
 public:
  void add(StageSpecFn spec, StageFactoryFn factory) override { items.push_back({spec, factory}); }
  void add_extension(ExtensionSpecFn spec) override { extensions.push_back(spec); }
  std::vector<detail::StageRegistration> items;
  std::vector<ExtensionSpecFn> extensions;
};

bool is_plugin_file(const fs::path& p) {
  const std::string name = p.filename().string();
  return name.rfind("mspipe_", 0) == 0 && p.extension() == ".so";
}

// The first bytes of a file (up to n), or fewer when it is shorter.
std::string head_bytes(const fs::path& file, std::size_t n) {
  std::ifstream in(file, std::ios::binary);
  std::string out(n, '\0');
  in.read(out.data(), static_cast<std::streamsize>(n));
  out.resize(static_cast<std::size_t>(in.gcount()));
  return out;
}

std::string escaped(const std::string& bytes) {
  std::string out;
  for (const unsigned char c : bytes) {
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char hex[5];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    }
  }
  return out;
}

// Why `file` cannot be a plugin for this process, checked on its bytes before
// dlopen: the loader maps the file's segments, and touching a page past the end
// of a truncated file is a SIGBUS inside dlopen, with no message. Empty when
// the ELF header, the program headers and the section headers fit the file.
std::string elf_problem(const fs::path& file) {
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(file, ec);
  if (ec) return "cannot read its size: " + ec.message();
  if (size == 0) return "the file is empty (0 bytes): an interrupted build or copy?";
  const std::string head = head_bytes(file, sizeof(Elf64_Ehdr));
  if (head.size() < SELFMAG || std::memcmp(head.data(), ELFMAG, SELFMAG) != 0)
    return "not an ELF shared object (it starts with '" + escaped(head.substr(0, 8)) + "')";
  if (head.size() < sizeof(Elf64_Ehdr))
    return "truncated: " + std::to_string(size) + " bytes, shorter than an ELF header";
  Elf64_Ehdr h;
  std::memcpy(&h, head.data(), sizeof h);
  // Compared with this executable: a plugin for another machine or word size cannot load.
  const std::string self = head_bytes("/proc/self/exe", sizeof(Elf64_Ehdr));
  if (self.size() == sizeof(Elf64_Ehdr)) {
    Elf64_Ehdr mine;
    std::memcpy(&mine, self.data(), sizeof mine);
    if (h.e_ident[EI_CLASS] != mine.e_ident[EI_CLASS] || h.e_ident[EI_DATA] != mine.e_ident[EI_DATA] ||
        h.e_machine != mine.e_machine)
      return "built for another machine (ELF class " + std::to_string(h.e_ident[EI_CLASS]) + ", machine " +
             std::to_string(h.e_machine) + "; this mspipe: class " + std::to_string(mine.e_ident[EI_CLASS]) +
             ", machine " + std::to_string(mine.e_machine) + ")";
  }
  if (h.e_ident[EI_CLASS] != ELFCLASS64) return "not a 64-bit ELF object";
  if (h.e_type != ET_DYN) return "not a shared object (ELF type " + std::to_string(h.e_type) + ")";
  const auto truncated = [&](std::uint64_t needed, const char* what) {
    return "truncated: " + std::to_string(size) + " bytes, but its " + what + " reach byte " + std::to_string(needed) +
           " (an interrupted build or copy?)";
  };
  const std::uint64_t ph_end = h.e_phoff + std::uint64_t(h.e_phnum) * h.e_phentsize;
  if (h.e_phentsize != sizeof(Elf64_Phdr) || ph_end > size) return truncated(ph_end, "program headers");
  const std::string ph = head_bytes(file, ph_end);
  if (ph.size() < ph_end) return truncated(ph_end, "program headers");
  for (int i = 0; i < h.e_phnum; ++i) {
    Elf64_Phdr p;
    std::memcpy(&p, ph.data() + h.e_phoff + std::size_t(i) * sizeof p, sizeof p);
    if (p.p_type == PT_LOAD && p.p_offset + p.p_filesz > size)
      return truncated(p.p_offset + p.p_filesz, "loadable segments");
  }
  const std::uint64_t sh_end = h.e_shoff + std::uint64_t(h.e_shnum) * h.e_shentsize;
  if (h.e_shoff != 0 && sh_end > size) return truncated(sh_end, "section headers");
  return "";
}

}  // namespace

Registry::Registry() = default;

// Stage types and extensions first (their specs may hold values made by
// plugin code), then the libraries, last.
Registry::~Registry() {
  types_.clear();
  extensions_.clear();
  libraries_.clear();
}

std::vector<fs::path> Registry::default_search_path() {
  std::vector<fs::path> folders;
  std::error_code ec;
  fs::path exe = fs::canonical("/proc/self/exe", ec);
  if (!ec) folders.push_back(exe.parent_path().parent_path() / MSPIPE_PLUGIN_SUBDIR);
  if (const char* env = std::getenv("MSPIPE_PLUGIN_PATH")) {
    std::stringstream ss(env);
    std::string item;
    while (std::getline(ss, item, ':'))
      if (!item.empty()) folders.emplace_back(item);
  }
  return folders;
}

void Registry::load_folders(const std::vector<fs::path>& folders) {
  for (const auto& folder : folders) {
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) continue;  // a missing folder on the path is not an error
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(folder, ec))
      if (entry.is_regular_file() && is_plugin_file(entry.path())) files.push_back(entry.path());
    std::sort(files.begin(), files.end());  // deterministic order
    for (const auto& f : files) load_file(f);
  }
}

void Registry::load_file(const fs::path& file) {
  const fs::path canonical = fs::weakly_canonical(file);
  for (const auto& p : plugins_)
    if (p.file == canonical) return;  // the same file reached twice through the path

  if (const std::string problem = elf_problem(canonical); !problem.empty())
    throw PluginError("cannot load plugin " + canonical.string() + ": " + problem);
  auto loaded = std::make_shared<LoadedPlugin>();
  try {
    // RTLD_NODELETE: a plugin stays mapped until the process exits, as
    // GStreamer keeps its plugins. Code a plugin pulls in keeps
    // process-lifetime singletons reachable only from its own globals;
    // unmapping it mid-process strands them (LeakSanitizer reported 7.7 KB
    // at exit) and would leak them anew on every reload. Boost.DLL passes the
    // native flag through to dlopen.
    const auto mode = boost::dll::load_mode::rtld_local | boost::dll::load_mode::rtld_now |
                      static_cast<boost::dll::load_mode::type>(RTLD_NODELETE);
    loaded->library.load(canonical.string(), mode);
  } catch (const std::exception& e) {
    throw PluginError("cannot load plugin " + canonical.string() + ": " + e.what() +
                      " (a plugin built against another mspipe version? rebuild it against this one)");
  }
  if (!loaded->library.has(kPluginEntrySymbol))
    throw PluginError("plugin " + canonical.string() + " has no entry '" + kPluginEntrySymbol +
                      "' (is MSPIPE_PLUGIN missing?)");
  using EntryFn = const PluginEntry*();
  const PluginEntry* entry = loaded->library.get_alias<EntryFn>(kPluginEntrySymbol)();
  if (entry == nullptr) throw PluginError("plugin " + canonical.string() + " returned no entry");
  if (entry->abi_version != static_cast<std::uint32_t>(core_abi_version()))
    throw PluginError("plugin " + canonical.string() + " has ABI version " + std::to_string(entry->abi_version) +
                      " but this mspipe core has ABI version " + std::to_string(core_abi_version()) +
                      ": rebuild the plugin against this mspipe");

  PluginInfo info;
  info.file = canonical;
  info.name = entry->name ? entry->name : "";
  info.version = entry->version ? entry->version : "";
  info.build_fingerprint = entry->build_fingerprint ? entry->build_fingerprint : "";
  info.abi_version = entry->abi_version;

  CollectingRegistrar registrar;
  try {
    entry->register_all(registrar);
  } catch (const std::exception& e) {
    throw PluginError("plugin " + canonical.string() + " failed to register its stages and extensions: " + e.what());
  }

  const std::size_t index = plugins_.size();
  plugins_.push_back(std::move(info));
  libraries_.push_back(loaded);
  try {
    for (const auto& r : registrar.items) add_from(index, r.spec, r.factory);
    for (const ExtensionSpecFn fn : registrar.extensions) add_extension_from(index, fn);
  } catch (...) {
    // Leave no half-registered plugin behind (the error propagates).
    for (auto it = types_.begin(); it != types_.end();)
      it = it->second.plugin == index ? types_.erase(it) : std::next(it);
    for (auto it = extensions_.begin(); it != extensions_.end();)
      it = it->second.plugin == index ? extensions_.erase(it) : std::next(it);
    plugins_.pop_back();
    libraries_.pop_back();
    throw;
  }
}

void Registry::add(StageSpecFn spec, StageFactoryFn factory, const std::string& origin) {
  add_from(builtin_origin(origin), spec, factory);
}

void Registry::add_extension(ExtensionSpecFn spec, const std::string& origin) {
  add_extension_from(builtin_origin(origin), spec);
}

// The index of the in-process "plugin" called `origin`, made on first use.
std::size_t Registry::builtin_origin(const std::string& origin) {
  std::size_t index = plugins_.size();
  for (std::size_t i = 0; i < plugins_.size(); ++i)
    if (plugins_[i].file == origin && libraries_[i] == nullptr) index = i;
  if (index == plugins_.size()) {
    PluginInfo info;
    info.file = origin;
    info.name = origin;
    info.version = MSPIPE_VERSION_STRING;
    info.build_fingerprint = core_build_fingerprint();
    info.abi_version = static_cast<std::uint32_t>(core_abi_version());
    plugins_.push_back(std::move(info));
    libraries_.push_back(nullptr);
  }
  return index;
}

void Registry::add_from(std::size_t plugin, StageSpecFn spec_fn, StageFactoryFn factory) {
  StageSpec spec("", "");
  try {
    spec = spec_fn();
  } catch (const std::exception& e) {
    throw PluginError("plugin " + plugins_[plugin].file.string() + ": a stage declaration threw: " + e.what());
  }
  const std::string type = spec.type();
  if (type.empty() || type.find_first_of(" \t\n:") != std::string::npos)
    throw PluginError("plugin " + plugins_[plugin].file.string() + " declares an invalid stage type name '" + type +
                      "'");
  auto it = types_.find(type);
  if (it != types_.end())
    throw PluginConflictError("stage type '" + type + "' is offered by two plugins: " +
                              plugins_[it->second.plugin].file.string() + " and " + plugins_[plugin].file.string());
  types_.emplace(type, StageType{std::move(spec), factory, plugin});
  plugins_[plugin].stage_types.push_back(type);
}

void Registry::add_extension_from(std::size_t plugin, ExtensionSpecFn spec_fn) {
  const std::string file = plugins_[plugin].file.string();
  ExtensionSpec spec;
  try {
    spec = spec_fn();
  } catch (const std::exception& e) {
    throw PluginError("plugin " + file + ": an extension declaration threw: " + e.what());
  }
  if (const std::string problem = extension_spec_problem(spec); !problem.empty())
    throw PluginError("plugin " + file + " declares an invalid extension: " + problem);
  auto key = std::make_pair(spec.kind, spec.name);
  auto it = extensions_.find(key);
  if (it != extensions_.end())
    throw PluginConflictError(extension_noun(spec.kind) + " '" + spec.name + "' is offered by two plugins: " +
                              plugins_[it->second.plugin].file.string() + " and " + file);
  plugins_[plugin].extensions.push_back(key);
  extensions_.emplace(std::move(key), ExtensionType{std::move(spec), plugin});
}

const ExtensionSpec* Registry::find_extension(const std::string& kind, const std::string& name) const {
  auto it = extensions_.find({kind, name});
  return it == extensions_.end() ? nullptr : &it->second.spec;
}

std::vector<std::string> Registry::extension_names(const std::string& kind) const {
  std::vector<std::string> names;
  for (const auto& [key, e] : extensions_)
    if (key.first == kind) names.push_back(key.second);
  return names;  // std::map: sorted
}

std::string Registry::extension_origin(const std::string& kind, const std::string& name) const {
  auto it = extensions_.find({kind, name});
  return it == extensions_.end() ? std::string() : plugins_[it->second.plugin].file.string();
}

std::vector<const ExtensionType*> Registry::extensions() const {
  std::vector<const ExtensionType*> all;
  for (const auto& [key, e] : extensions_) all.push_back(&e);
  return all;
}

const StageType* Registry::find(const std::string& type) const {
  auto it = types_.find(type);
  return it == types_.end() ? nullptr : &it->second;
}

std::vector<std::string> Registry::type_names() const {
  std::vector<std::string> names;
  for (const auto& [name, t] : types_) names.push_back(name);
  return names;
}

std::shared_ptr<const void> Registry::library_handle(const StageType& type) const { return libraries_.at(type.plugin); }

std::shared_ptr<Stage> Registry::create(const StageType& type) const {
  std::shared_ptr<LoadedPlugin> keep = libraries_.at(type.plugin);
  std::unique_ptr<Stage> stage = type.factory();
  if (!stage) throw Error("the factory of stage type '" + type.spec.type() + "' returned nothing");
  // The deleter holds the library: it stays loaded until the stage is gone.
  return std::shared_ptr<Stage>(stage.release(), [keep](Stage* s) { delete s; });
}

}  // namespace mspipe
