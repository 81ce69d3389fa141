// mspipe: the command-line tool (see docs/contract.md for what it promises).
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstring>
#include <ctime>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <variant>

#include "mspipe/artifact.hpp"
#include "mspipe/runtime/pipeline.hpp"
#include "mspipe/runtime/registry.hpp"
#include "mspipe/runtime/run_folder.hpp"
#include "mspipe/runtime/runner.hpp"
#include "mspipe/version.hpp"

namespace fs = std::filesystem;
using namespace mspipe;

namespace {

enum Exit {
  kOk = 0,
  kStageFailed = 1,
  kUsage = 2,
  kGate = 3,
  kData = 65,
  kPlugin = 69,
  kConfig = 78,
  kInterrupted = 130
};

const char* kMainHelp = R"(mspipe — perception pipelines for surgical robots

usage:
  mspipe run PIPELINE.yaml [--set NAME=VALUE]... [--out DIR] [--sequential] [--quiet]
  mspipe validate PIPELINE.yaml [--set NAME=VALUE]...
  mspipe plugins [--json]
  mspipe inspect STAGE_TYPE [--json]
  mspipe graph PIPELINE.yaml [--format dot|text] [--set NAME=VALUE]...
  mspipe --version | --help
  mspipe COMMAND --help

Plugins are loaded from the plugin folder beside the executable
(../lib/mspipe/plugins), then from each folder of MSPIPE_PLUGIN_PATH.

exit codes: 0 ok, 1 stage failed, 2 usage, 3 quality gate failed, 65 bad input
data, 69 plugin not loadable, 78 invalid pipeline, 129 130 143 interrupted
(SIGHUP, SIGINT, SIGTERM)
)";

const char* kRunHelp = R"(usage: mspipe run PIPELINE.yaml [--set NAME=VALUE]... [--out DIR] [--sequential] [--quiet]

Validates the pipeline, configures every stage, then runs it.
  --set NAME=VALUE  override the pipeline argument NAME (repeatable); relative
                    paths given here resolve against the working folder
  --out DIR         output folder (default runs/<pipeline>-<UTC time>/)
  --sequential      one thread, deterministic order (default: one thread per node)
  --quiet           only warnings and errors
Writes pipeline.resolved.yaml, metrics.json and the stages' artifacts into the
output folder. Ctrl-C ends the sources' streams and flushes every output; a
second Ctrl-C quits at once (no artifact is ever left half-written).
)";

const char* kValidateHelp = R"(usage: mspipe validate PIPELINE.yaml [--set NAME=VALUE]...

Checks the pipeline against the loaded plugins without running anything and
prints every problem as FILE:LINE:COL: error: MESSAGE. Exit 0 when valid, 78 otherwise.
)";

const char* kPluginsHelp = R"(usage: mspipe plugins [--json]

Lists every loaded plugin file with its version, ABI and build fingerprint, and
the stage types it offers; then the dynamic-feature filters the plugins
registered (slam.orb's `filters`). Runs no stage code beyond the declarations.
)";

const char* kInspectHelp = R"(usage: mspipe inspect STAGE_TYPE|FILTER [--json]

Shows a stage type's ports (name, type) and parameters (type, default, range,
unit, help), or a dynamic-feature filter's parameters (set in slam.orb's
filter_params as FILTER.PARAM=VALUE). Runs no stage code beyond the declarations.
)";

const char* kGraphHelp = R"(usage: mspipe graph PIPELINE.yaml [--format dot|text] [--set NAME=VALUE]...

Prints the validated pipeline graph as text (default) or Graphviz dot.
)";

struct Cli {
  std::string command;
  std::vector<std::string> positional;
  PipelineOverrides overrides;
  std::string out;
  std::string format = "text";
  bool sequential = false, quiet = false, json = false, help = false;
};

[[noreturn]] void usage_error(const std::string& message) {
  std::cerr << "mspipe: " << message << "\nrun 'mspipe --help' for usage\n";
  std::exit(kUsage);
}

Cli parse_cli(int argc, char** argv) {
  Cli cli;
  if (argc < 2) usage_error("no command given");
  cli.command = argv[1];
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* flag) -> std::string {
      if (i + 1 >= argc) usage_error(std::string(flag) + " needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      cli.help = true;
    } else if (a == "--set") {
      const std::string kv = value("--set");
      const auto eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) usage_error("--set takes NAME=VALUE, got '" + kv + "'");
      cli.overrides.set[kv.substr(0, eq)] = kv.substr(eq + 1);
    } else if (a.rfind("--set=", 0) == 0) {
      const std::string kv = a.substr(6);
      const auto eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) usage_error("--set takes NAME=VALUE, got '" + kv + "'");
      cli.overrides.set[kv.substr(0, eq)] = kv.substr(eq + 1);
    } else if (a == "--out") {
      cli.out = value("--out");
    } else if (a == "--format") {
      cli.format = value("--format");
    } else if (a == "--sequential") {
      cli.sequential = true;
    } else if (a == "--quiet" || a == "-q") {
      cli.quiet = true;
    } else if (a == "--json") {
      cli.json = true;
    } else if (a.size() > 1 && a[0] == '-') {
      usage_error("unknown option '" + a + "' for '" + cli.command + "'");
    } else {
      cli.positional.push_back(a);
    }
  }
  return cli;
}

// Which options each command takes; anything else is a usage error.
void check_options(const Cli& cli, bool takes_set, bool takes_run_flags, bool takes_json, bool takes_format) {
  if (!takes_set && !cli.overrides.set.empty()) usage_error("'" + cli.command + "' takes no --set");
  if (!takes_run_flags && (cli.sequential || cli.quiet || !cli.out.empty()))
    usage_error("--out, --sequential and --quiet belong to 'run'");
  if (!takes_json && cli.json) usage_error("'" + cli.command + "' takes no --json");
  if (!takes_format && cli.format != "text") usage_error("--format belongs to 'graph'");
}

std::vector<std::string> load_registry_listing_problems(Registry& registry,
                                                        std::vector<std::string>* conflicts = nullptr);

// For run, validate, graph and inspect: a plugin file that cannot be loaded
// (truncated, not a plugin, another ABI) is skipped with a warning naming it,
// since the pipeline may not need it; a stage type offered twice is still
// refused (69). Returns the skipped files' messages: a pipeline whose stage
// type is missing while some were skipped fails with 69, not as a typo.
std::vector<std::string> load_registry(Registry& registry) {
  std::vector<std::string> conflicts;
  const std::vector<std::string> problems = load_registry_listing_problems(registry, &conflicts);
  if (!conflicts.empty()) throw PluginConflictError(conflicts.front());
  std::vector<std::string> skipped;
  for (const std::string& problem : problems) {
    std::cerr << "mspipe: warning: skipped a plugin file: " << problem << "\n";
    skipped.push_back(problem);
  }
  return skipped;
}

// After a pipeline failed to load: when its unknown stage types may be in a
// skipped plugin file, that (69), not the pipeline (78), is the problem.
bool missing_types_may_be_in_skipped_plugins(const Pipeline& pipeline, const std::vector<std::string>& skipped) {
  if (skipped.empty()) return false;
  std::string missing;
  for (const auto& node : pipeline.nodes)
    if (!node.stage && missing.find("'" + node.type + "'") == std::string::npos)
      missing += (missing.empty() ? "'" : ", '") + node.type + "'";
  if (missing.empty()) return false;
  std::cerr << "mspipe: error: no loaded plugin offers stage type " << missing << ", and " << skipped.size()
            << " plugin file(s) could not be loaded (above): fix or remove them\n";
  return true;
}

// For `plugins`: every plugin file of the search path (the files
// Registry::load_folders takes, in its order) loaded one by one, so a bad one
// is named and the good ones are still listed. The problems, one per bad file
// (stage types offered twice also in `conflicts`).
std::vector<std::string> load_registry_listing_problems(Registry& registry, std::vector<std::string>* conflicts) {
  std::vector<std::string> problems;
  for (const auto& folder : Registry::default_search_path()) {
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) continue;
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
      const std::string name = entry.path().filename().string();
      if (entry.is_regular_file() && name.rfind("mspipe_", 0) == 0 && entry.path().extension() == ".so")
        files.push_back(entry.path());
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      try {
        registry.load_file(f);
      } catch (const PluginConflictError& e) {
        problems.push_back(e.what());
        if (conflicts) conflicts->push_back(e.what());
      } catch (const PluginError& e) {
        problems.push_back(e.what());
      }
    }
  }
  return problems;
}

bool load(const Cli& cli, const Registry& registry, Pipeline& pipeline) {
  if (cli.positional.size() != 1) usage_error("'" + cli.command + "' takes one pipeline file");
  const fs::path file = cli.positional[0];
  std::error_code ec;
  // Not only regular files: `mspipe validate <(generate)` reads a pipe.
  if (!fs::exists(file, ec)) usage_error("no pipeline file '" + file.string() + "'");
  if (fs::is_directory(file, ec)) usage_error("'" + file.string() + "' is a folder, not a pipeline file");
  Diagnostics diags;
  pipeline = load_pipeline(file, cli.overrides, registry, diags);
  diags.print(std::cerr);
  if (diags.has_errors()) {
    std::cerr << file.string() << ": " << diags.error_count() << " error" << (diags.error_count() == 1 ? "" : "s")
              << "\n";
    return false;
  }
  return true;
}

std::string utc_stamp() {
  std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
  return buf;
}

// runs/<pipeline>-<UTC time>, with -2, -3... when a run of the same second has it.
fs::path default_out_folder(const std::string& pipeline_name) {
  const fs::path base = fs::path("runs") / (pipeline_name + "-" + utc_stamp());
  fs::path candidate = base;
  std::error_code ec;
  for (int n = 2; fs::exists(candidate, ec) && n < 1000; ++n) candidate = base.string() + "-" + std::to_string(n);
  return candidate;
}

std::atomic<bool> g_stop{false};
std::atomic<int> g_interrupts{0};

std::atomic<int> g_signal{0};

void on_interrupt(int signo) {
  if (g_interrupts.fetch_add(1) >= 1) _exit(128 + signo);  // second Ctrl-C: now
  g_signal = signo;
  g_stop = true;
}

int cmd_run(const Cli& cli) {
  check_options(cli, true, true, false, false);
  // First, so that a Ctrl-C during start-up also ends the run cleanly.
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sa.sa_flags = SA_RESTART;  // blocking reads in stages are resumed, not failed with EINTR
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGHUP, &sa, nullptr);  // a closed terminal: the same clean end, 129
  Registry registry;
  const std::vector<std::string> skipped = load_registry(registry);
  Pipeline pipeline;
  if (!load(cli, registry, pipeline))
    return missing_types_may_be_in_skipped_plugins(pipeline, skipped) ? kPlugin : kConfig;

  const fs::path out = cli.out.empty() ? default_out_folder(pipeline.name) : fs::path(cli.out);
  // Taken for the whole run: a second run into this folder is refused, the
  // previous run's outputs and a killed run's leftovers are removed.
  std::unique_ptr<RunFolder> folder;
  try {
    folder = std::make_unique<RunFolder>(out);
  } catch (const Error& e) {
    std::cerr << "mspipe: error: " << e.what() << "\n";
    return kData;
  }
  // A run must not replace what it is about to read (a recording made by the
  // previous run in this folder, say): refused before anything is removed.
  for (const auto& node : pipeline.nodes) {
    for (const auto& [param, value] : node.params.values()) {
      std::vector<std::string> texts;
      if (const auto* text = std::get_if<std::string>(&value)) texts.push_back(*text);
      if (const auto* list = std::get_if<std::vector<std::string>>(&value)) texts = *list;
      for (const auto& text : texts) {
        if (text.empty() || text[0] != '/') continue;  // inputs are resolved to absolute paths; artifacts are relative
        const std::string held = folder->previous_output_holding(text);
        if (held.empty()) continue;
        std::cerr << "mspipe: error: node '" << node.name << "', parameter '" << param << "': " << text << " is inside "
                  << (out / held).string() << ", an output of the previous run in " << out.string()
                  << ", which this run would replace: give another --out, or move it out of that folder\n";
        return kData;
      }
    }
  }
  try {
    folder->replace_previous_outputs();
  } catch (const Error& e) {
    std::cerr << "mspipe: error: " << e.what() << "\n";
    return kData;
  }
  if (!cli.quiet && !folder->removed_outputs().empty())
    std::cerr << "mspipe: replacing the outputs of the previous run in " << out.string() << " ("
              << folder->removed_outputs().size() << " entries)\n";
  if (!folder->removed_leftovers().empty())
    std::cerr << "mspipe: warning: removed " << folder->removed_leftovers().size()
              << " temporary leftover(s) of an interrupted run in " << out.string() << " (e.g. "
              << folder->removed_leftovers().front() << ")\n";
  try {
    // The first write: an output folder that cannot be written is refused before any stage runs.
    folder->record("pipeline.resolved.yaml");
    folder->record("metrics.json");
    write_file_atomically(out / "pipeline.resolved.yaml", resolved_yaml(pipeline));
  } catch (const Error& e) {
    std::cerr << "mspipe: error: cannot write into the output folder " << out.string() << ": " << e.what() << "\n";
    return kData;
  }

  RunOptions options;
  options.sequential = cli.sequential;
  options.out_dir = out;
  options.folder = folder.get();
  options.quiet = cli.quiet;
  options.stop = &g_stop;
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  double last_log = 0;
  if (!cli.quiet) {
    options.progress_interval_s = tty ? 0.25 : 1.0;
    options.progress = [&](std::uint64_t done, std::uint64_t total, double elapsed) {
      const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
      std::ostringstream line;
      line << done;
      if (total > 0) line << "/" << total;
      line << " frames, " << std::fixed << std::setprecision(1) << rate << " /s";
      if (total > done && rate > 0) line << ", ETA " << std::setprecision(0) << (total - done) / rate << " s";
      if (tty) {
        std::cerr << "\r\033[K" << line.str() << std::flush;
      } else if (elapsed - last_log >= 10.0) {
        last_log = elapsed;
        std::cerr << "progress: " << line.str() << "\n";
      }
    };
  }
  RunResult result = run_pipeline(pipeline, registry, options);
  if (tty && !cli.quiet) std::cerr << "\n";
  write_file_atomically(out / "metrics.json", metrics_json(result.metrics));
  if (const auto foreign = folder->foreign_entries(); !foreign.empty()) {
    std::string names;
    for (std::size_t i = 0; i < foreign.size() && i < 5; ++i) names += (i ? ", " : "") + foreign[i];
    if (foreign.size() > 5) names += ", ... (" + std::to_string(foreign.size()) + " in all)";
    std::cerr << "mspipe: warning: " << out.string() << " also holds " << names
              << ", which this run did not write and no recorded run wrote (left as they are)\n";
  }

  const std::string where = " (outputs in " + out.string() + ")";
  switch (result.status) {
    case RunResult::Status::kOk:
      if (!cli.quiet) std::cerr << "mspipe: run finished" << where << "\n";
      return kOk;
    case RunResult::Status::kStageFailed:
      std::cerr << "mspipe: error: node '" << result.failed_node << "' failed: " << result.message << where << "\n";
      return kStageFailed;
    case RunResult::Status::kDataError:
      // Configuration-time messages already name their node.
      std::cerr << "mspipe: error: unreadable or malformed input: "
                << (result.message.rfind("node '", 0) == 0 ? "" : "node '" + result.failed_node + "': ")
                << result.message << where << "\n";
      return kData;
    case RunResult::Status::kConfigError:
      std::cerr << "mspipe: error: " << result.message << "\n";
      return kConfig;
    case RunResult::Status::kQualityGateFailed:
      std::cerr << "mspipe: quality gate failed:\n" << result.message << "\n" << where << "\n";
      return kGate;
    case RunResult::Status::kInterrupted:
      std::cerr << "mspipe: interrupted; outputs flushed" << where << "\n";
      if (!result.message.empty() && !cli.quiet) std::cerr << "mspipe: " << result.message << "\n";
      return 128 + (g_signal ? g_signal.load() : SIGINT);  // 129 SIGHUP, 130 Ctrl-C, 143 SIGTERM
  }
  return kStageFailed;
}

int cmd_validate(const Cli& cli) {
  check_options(cli, true, false, false, false);
  Registry registry;
  const std::vector<std::string> skipped = load_registry(registry);
  Pipeline pipeline;
  if (!load(cli, registry, pipeline))
    return missing_types_may_be_in_skipped_plugins(pipeline, skipped) ? kPlugin : kConfig;
  std::cout << pipeline.file.string() << ": valid (" << pipeline.nodes.size() << " nodes, " << pipeline.edges.size()
            << " edges)\n";
  return kOk;
}

int cmd_graph(const Cli& cli) {
  check_options(cli, true, false, false, true);
  if (cli.format != "text" && cli.format != "dot") usage_error("--format is dot or text, got '" + cli.format + "'");
  Registry registry;
  const std::vector<std::string> skipped = load_registry(registry);
  Pipeline pipeline;
  if (!load(cli, registry, pipeline))
    return missing_types_may_be_in_skipped_plugins(pipeline, skipped) ? kPlugin : kConfig;
  std::cout << (cli.format == "dot" ? graph_dot(pipeline) : graph_text(pipeline));
  return kOk;
}

std::string fingerprint_core(const std::string& fp) { return fp.substr(0, fp.find("; PCL")); }

int cmd_plugins(const Cli& cli) {
  check_options(cli, false, false, true, false);
  if (!cli.positional.empty()) usage_error("'plugins' takes no file");
  Registry registry;
  const std::vector<std::string> problems = load_registry_listing_problems(registry);
  const int code = problems.empty() ? kOk : kPlugin;
  for (const std::string& problem : problems) std::cerr << "mspipe: error: " << problem << "\n";
  const auto& plugins = registry.plugins();
  if (cli.json) {
    std::cout << "{\"core\": {\"version\": " << json_quote(MSPIPE_VERSION_STRING) << ", \"abi\": " << core_abi_version()
              << ", \"build\": " << json_quote(core_build_fingerprint()) << "},\n \"plugins\": [";
    for (std::size_t i = 0; i < plugins.size(); ++i) {
      const auto& p = plugins[i];
      std::cout << (i ? ",\n  " : "\n  ") << "{\"file\": " << json_quote(p.file.string())
                << ", \"name\": " << json_quote(p.name) << ", \"version\": " << json_quote(p.version)
                << ", \"abi\": " << p.abi_version << ", \"build\": " << json_quote(p.build_fingerprint)
                << ", \"stages\": [";
      for (std::size_t s = 0; s < p.stage_types.size(); ++s) {
        const StageType* t = registry.find(p.stage_types[s]);
        std::cout << (s ? ", " : "") << "{\"type\": " << json_quote(p.stage_types[s])
                  << ", \"summary\": " << json_quote(t ? t->spec.summary() : "") << "}";
      }
      std::cout << "], \"extensions\": [";
      for (std::size_t e = 0; e < p.extensions.size(); ++e) {
        const auto& [kind, name] = p.extensions[e];
        const ExtensionSpec* x = registry.find_extension(kind, name);
        std::cout << (e ? ", " : "") << "{\"kind\": " << json_quote(kind) << ", \"name\": " << json_quote(name)
                  << ", \"summary\": " << json_quote(x ? x->summary : "") << "}";
      }
      std::cout << "]}";
    }
    std::cout << "\n ],\n \"errors\": [";
    for (std::size_t i = 0; i < problems.size(); ++i) std::cout << (i ? ",\n  " : "\n  ") << json_quote(problems[i]);
    std::cout << "\n ]}\n";
    return code;
  }
  std::cout << "mspipe " << MSPIPE_VERSION_STRING << " (ABI " << core_abi_version() << "; " << core_build_fingerprint()
            << ")\n";
  if (plugins.empty()) std::cout << "no plugins found (searched the plugin folder and MSPIPE_PLUGIN_PATH)\n";
  for (const auto& p : plugins) {
    std::cout << "\n"
              << p.file.string() << "\n  plugin " << p.name << " " << p.version << ", ABI " << p.abi_version << "; "
              << p.build_fingerprint << "\n";
    if (fingerprint_core(p.build_fingerprint) != fingerprint_core(core_build_fingerprint()))
      std::cout << "  warning: built with other compiler or library versions than this core\n";
    for (const auto& type : p.stage_types) {
      const StageType* t = registry.find(type);
      std::cout << "  " << std::left << std::setw(32) << type << " " << (t ? t->spec.summary() : "") << "\n";
    }
    for (const auto& [kind, name] : p.extensions) {
      const ExtensionSpec* x = registry.find_extension(kind, name);
      std::cout << "  " << std::left << std::setw(32) << name << " " << extension_noun(kind) << ": "
                << (x ? x->summary : "") << "\n";
    }
  }
  if (!registry.extensions().empty())
    std::cout << "\n(extensions are selected by name in a stage's parameters, e.g. slam.orb's `filters`; "
                 "`mspipe inspect NAME` shows their parameters)\n";
  return code;  // the bad files were named on stderr, first
}

std::string default_text(const ParamSpec& p) {
  if (p.has_default()) return format_value(p.default_value());
  return p.required() ? "(required)" : "(optional)";
}

void print_params(const std::vector<ParamSpec>& params) {
  if (params.empty()) std::cout << "  (none)\n";
  for (const auto& p : params) {
    std::cout << "  " << p.name() << " (" << to_string(p.type()) << ") = " << default_text(p);
    if (!p.constraint_text().empty()) std::cout << "  " << p.constraint_text();
    if (!p.unit_text().empty()) std::cout << "  [" << p.unit_text() << "]";
    std::cout << "\n";
    if (!p.help_text().empty()) std::cout << "      " << p.help_text() << "\n";
  }
}

std::string params_json(const std::vector<ParamSpec>& params) {
  std::string out = "[";
  for (std::size_t i = 0; i < params.size(); ++i) {
    const auto& p = params[i];
    out += (i ? ",\n  " : "\n  ") + std::string("{\"name\": ") + json_quote(p.name()) +
           ", \"type\": " + json_quote(to_string(p.type())) +
           ", \"default\": " + (p.has_default() ? json_quote(format_value(p.default_value())) : "null") +
           ", \"required\": " + (p.required() ? "true" : "false") + ", \"range\": " + json_quote(p.constraint_text()) +
           ", \"unit\": " + json_quote(p.unit_text()) + ", \"help\": " + json_quote(p.help_text()) + "}";
  }
  return out + "\n ]";
}

// An extension (a feature filter of slam.orb, say), as `inspect` shows it:
// offered by a plugin, configured through the parameters of a stage that selects it.
int inspect_extension(const Registry& registry, const ExtensionType& x, bool json) {
  const ExtensionSpec& e = x.spec;
  const std::string file = registry.plugins()[x.plugin].file.string();
  if (json) {
    std::cout << "{\"kind\": " << json_quote(e.kind) << ", \"name\": " << json_quote(e.name)
              << ", \"summary\": " << json_quote(e.summary) << ", \"plugin\": " << json_quote(file)
              << ", \"interface_version\": " << e.interface_version << ", \"properties\": {";
    for (std::size_t i = 0; i < e.properties.size(); ++i)
      std::cout << (i ? ", " : "") << json_quote(e.properties[i].first) << ": " << json_quote(e.properties[i].second);
    std::cout << "},\n \"params\": " << params_json(e.params) << "}\n";
    return kOk;
  }
  std::cout << e.name << ": " << e.summary << "\n  " << extension_noun(e.kind) << ", from " << file << "\n";
  for (const auto& [key, value] : e.properties) std::cout << "  " << key << ": " << value << "\n";
  std::cout << "\nparameters:\n";
  print_params(e.params);
  return kOk;
}

int cmd_inspect(const Cli& cli) {
  check_options(cli, false, false, true, false);
  if (cli.positional.size() != 1) usage_error("'inspect' takes one stage type");
  Registry registry;
  const std::vector<std::string> skipped = load_registry(registry);
  const std::string& name = cli.positional[0];
  const StageType* t = registry.find(name);
  if (!t) {
    std::vector<const ExtensionType*> found;
    std::vector<std::string> known = registry.type_names();
    for (const ExtensionType* x : registry.extensions()) {
      if (x->spec.name == name) found.push_back(x);
      known.push_back(x->spec.name);
    }
    if (found.size() == 1) return inspect_extension(registry, *found.front(), cli.json);
    if (found.size() > 1) {
      std::cerr << "mspipe: error: '" << name << "' names extensions of " << found.size() << " kinds:";
      for (const ExtensionType* x : found) std::cerr << " " << x->spec.kind;
      std::cerr << "; each is shown in `mspipe plugins`\n";
      return kUsage;
    }
    std::cerr << "mspipe: error: unknown stage type or extension '" << name << "'" << did_you_mean(name, known)
              << " (see `mspipe plugins`; plugins are searched in the build's plugin folder, then in each folder of "
                 "MSPIPE_PLUGIN_PATH, colon-separated)\n";
    if (!skipped.empty()) {
      std::cerr << "mspipe: error: " << skipped.size()
                << " plugin file(s) could not be loaded (above): it may be in one of them\n";
      return kPlugin;
    }
    return kUsage;
  }
  const StageSpec& s = t->spec;
  const PluginInfo& plugin = registry.plugins()[t->plugin];
  if (cli.json) {
    auto ports = [](const std::vector<PortSpec>& list, bool inputs) {
      std::string out = "[";
      for (std::size_t i = 0; i < list.size(); ++i) {
        const auto& p = list[i];
        out += (i ? ", " : "") + std::string("{\"name\": ") + json_quote(p.name) + ", \"type\": " + json_quote(p.type);
        if (!p.same_as.empty()) out += ", \"same_as\": " + json_quote(p.same_as);
        if (inputs)
          out += std::string(", \"optional\": ") + (p.optional() ? "true" : "false") +
                 ", \"latched\": " + (p.latched() ? "true" : "false");
        out += ", \"help\": " + json_quote(p.help) + "}";
      }
      return out + "]";
    };
    std::cout << "{\"type\": " << json_quote(s.type()) << ", \"summary\": " << json_quote(s.summary())
              << ", \"description\": " << json_quote(s.description_text())
              << ", \"plugin\": " << json_quote(plugin.file.string()) << ",\n \"inputs\": " << ports(s.inputs(), true)
              << ",\n \"outputs\": " << ports(s.outputs(), false) << ",\n \"params\": " << params_json(s.params())
              << "}\n";
    return kOk;
  }
  std::cout << s.type() << ": " << s.summary() << "\n  plugin: " << plugin.file.string() << "\n";
  if (!s.description_text().empty()) std::cout << "\n" << s.description_text() << "\n";
  auto print_ports = [](const char* title, const std::vector<PortSpec>& list) {
    std::cout << "\n" << title << ":\n";
    if (list.empty()) std::cout << "  (none)\n";
    for (const auto& p : list) {
      std::string type = p.same_as.empty() ? p.type : "same as input '" + p.same_as + "'";
      std::string flags;
      if (p.optional()) flags += " optional";
      if (p.latched()) flags += " latched";
      std::cout << "  " << std::left << std::setw(16) << p.name << " " << std::setw(22) << type << flags
                << (p.help.empty() ? "" : "  " + p.help) << "\n";
    }
  };
  print_ports("inputs", s.inputs());
  print_ports("outputs", s.outputs());
  std::cout << "\nparameters:\n";
  print_params(s.params());
  return kOk;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && (std::strcmp(argv[1], "--version") == 0)) {
    std::cout << "mspipe " << MSPIPE_VERSION_STRING << " (plugin ABI " << core_abi_version() << "; "
              << core_build_fingerprint() << ")\n";
    return kOk;
  }
  if (argc >= 2 &&
      (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0 || std::strcmp(argv[1], "help") == 0)) {
    std::cout << kMainHelp;
    return kOk;
  }
  const Cli cli = parse_cli(argc, argv);
  struct Command {
    const char* name;
    int (*run)(const Cli&);
    const char* help;
  };
  static const Command commands[] = {{"run", cmd_run, kRunHelp},
                                     {"validate", cmd_validate, kValidateHelp},
                                     {"plugins", cmd_plugins, kPluginsHelp},
                                     {"inspect", cmd_inspect, kInspectHelp},
                                     {"graph", cmd_graph, kGraphHelp}};
  for (const auto& c : commands) {
    if (cli.command != c.name) continue;
    if (cli.help) {
      std::cout << c.help;
      return kOk;
    }
    try {
      return c.run(cli);
    } catch (const PluginError& e) {
      std::cerr << "mspipe: error: " << e.what() << "\n";
      return kPlugin;
    } catch (const std::exception& e) {
      std::cerr << "mspipe: error: " << e.what() << "\n";
      return kStageFailed;
    }
  }
  std::vector<std::string> names;
  for (const auto& c : commands) names.emplace_back(c.name);
  usage_error("unknown command '" + cli.command + "'" + did_you_mean(cli.command, names));
}
