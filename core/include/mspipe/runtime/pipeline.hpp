// Pipeline files: parsing, argument substitution and validation of the whole
// graph against the registry's declarations, before any stage exists. Every
// problem is collected in one pass (see docs/contract.md for the format).
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "mspipe/export.hpp"
#include "mspipe/params.hpp"
#include "mspipe/runtime/diagnostics.hpp"
#include "mspipe/runtime/registry.hpp"

namespace mspipe {

inline constexpr int kPipelineFormatVersion = 1;

struct PipelineArg {
  std::string name;
  std::string value;  ///< after --set
  std::string help;
  bool overridden = false;  ///< set on the command line
  SourceLocation location;
};

struct PipelineNode {
  std::string name;
  std::string type;
  const StageType* stage = nullptr;  ///< null when the type is unknown
  Params params;                     ///< validated, defaults filled, paths resolved
  SourceLocation location;
  /// Resolved type of each output port (same_as ports take their input's type).
  std::vector<std::string> output_types;
};

struct PipelineEdge {
  std::string from_node, from_port, to_node, to_port;
  int from = -1, to = -1;              ///< node indexes
  int from_index = -1, to_index = -1;  ///< port indexes
  SourceLocation location;
};

struct Pipeline {
  std::filesystem::path file;
  std::string name;  ///< the file's stem
  std::string description;
  std::vector<PipelineArg> args;
  std::vector<PipelineNode> nodes;  ///< in file order
  std::vector<PipelineEdge> edges;
  std::vector<int> topological_order;

  int node_index(const std::string& name) const;
};

struct PipelineOverrides {
  std::map<std::string, std::string> set;  ///< --set NAME=VALUE
  /// Relative paths that come from --set values resolve against this folder
  /// (the user's working folder); those written in the file, against the file's.
  std::filesystem::path working_dir = std::filesystem::current_path();
};

/// What `${MSPIPE_DATA}` stands for in every pipeline: the folder of
/// mspipe's data (models, the SLAM vocabulary, the canned pipelines), so that a
/// pipeline copied anywhere still finds them. The environment variable
/// MSPIPE_DATA when set, else share/mspipe beside the executable's folder
/// (PREFIX/share/mspipe when installed; the build tree has the same layout).
MSPIPE_API std::filesystem::path mspipe_data_dir();

/// Parses and validates. On any problem `diags` has errors and the returned
/// pipeline must not be run.
MSPIPE_API Pipeline load_pipeline(const std::filesystem::path& file, const PipelineOverrides& overrides,
                                  const Registry& registry, Diagnostics& diags);
/// Same, from text (tests); `file` names it in diagnostics and gives the folder.
MSPIPE_API Pipeline parse_pipeline(const std::string& text, const std::filesystem::path& file,
                                   const PipelineOverrides& overrides, const Registry& registry, Diagnostics& diags);

/// The pipeline with every argument and default filled in.
MSPIPE_API std::string resolved_yaml(const Pipeline& pipeline);
/// `mspipe graph`: "dot" (Graphviz) or "text".
MSPIPE_API std::string graph_text(const Pipeline& pipeline);
MSPIPE_API std::string graph_dot(const Pipeline& pipeline);

}  // namespace mspipe
