// Checks shared by every YAML file mspipe reads with positions (pipelines,
// procedures): the 1-based position of a node, the name of a node's kind for
// messages, and the structural mistakes yaml-cpp 0.7 accepts silently.
#pragma once

#include <string>

#include "mspipe/export.hpp"
#include "mspipe/runtime/diagnostics.hpp"

namespace YAML {
class Node;
class Mark;
}  // namespace YAML

namespace mspipe {

/// 1-based line and column of a mark or node; {0, 0} when yaml-cpp has none.
MSPIPE_API SourceLocation yaml_location(const YAML::Mark& mark);
MSPIPE_API SourceLocation yaml_location(const YAML::Node& node);

/// "a map", "a list", "a scalar", "nothing" or "an undefined value", for messages.
MSPIPE_API const char* yaml_kind_name(const YAML::Node& node);

/// Reports to `diagnostics` (as errors in `file`) every duplicate map key
/// (yaml-cpp keeps the last one silently; a duplicate is almost always a
/// copy-paste mistake), every key that is not a scalar, and an alias that
/// contains itself (which would make any later walk loop). Shared alias
/// targets are walked once. `duplicate_what` names a key in the message
/// ("key", "name"). Returns false when the walk had to stop early (a
/// self-containing alias or a non-scalar key): the document must not be walked.
MSPIPE_API bool check_yaml_structure(const YAML::Node& root, const std::string& file, Diagnostics& diagnostics,
                                     const std::string& duplicate_what = "key");

/// Where a text would make yaml-cpp 0.7's parser loop for ever, allocating
/// without bound (found by fuzzing: the 6-byte file ",edges", and '- a\n,'):
/// the token at which its document loop (YAML::LoadAll) would start document
/// after empty document without consuming anything; always a ',' where no
/// list holds it. {0, 0} when there is none, or when a syntax error comes
/// first (YAML::Load reports that). Call it before YAML::Load or LoadAll.
MSPIPE_API SourceLocation yaml_parser_hang_at(const std::string& text);

/// For a file that must hold keys and values (a pipeline, a procedure, a
/// calibration): where a document's root is a quoted scalar that is no key,
/// e.g. '"a" b'. yaml-cpp 0.7 also loops for ever on some texts after such a
/// root (found by fuzzing: quoted scalars in a row, then text and a ',' lines
/// later), and no file of keys and values has one. {0, 0} when there is none
/// (or when a ',' at the start of a document comes first). Call it after
/// yaml_parser_hang_at, before YAML::Load.
MSPIPE_API SourceLocation yaml_quoted_root_at(const std::string& text);

}  // namespace mspipe
