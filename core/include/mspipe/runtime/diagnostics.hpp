// Problems found in a pipeline file, each with its position, printed as
// `FILE:LINE:COL: error: message` (1-based line and column).
#pragma once

#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "mspipe/export.hpp"

namespace mspipe {

struct SourceLocation {
  int line = 0;    ///< 1-based; 0 when the problem has no position
  int column = 0;  ///< 1-based
};

struct Diagnostic {
  enum class Severity { kError, kWarning };
  Severity severity = Severity::kError;
  std::string file;
  SourceLocation location;
  std::string message;
};

class MSPIPE_API Diagnostics {
 public:
  void error(const std::string& file, SourceLocation at, std::string message);
  void warning(const std::string& file, SourceLocation at, std::string message);
  bool has_errors() const;
  std::size_t error_count() const;
  /// In file order (line, then column), then in the order found.
  std::vector<Diagnostic> sorted() const;
  const std::vector<Diagnostic>& all() const { return items_; }
  void print(std::ostream& os) const;

 private:
  std::vector<Diagnostic> items_;
};

MSPIPE_API std::string format_diagnostic(const Diagnostic& d);

/// The candidate nearest to `name` by edit distance when it is close enough to
/// be a likely typo; empty otherwise.
MSPIPE_API std::string closest_match(std::string_view name, const std::vector<std::string>& candidates);
/// " (did you mean 'x'?)" or "".
MSPIPE_API std::string did_you_mean(std::string_view name, const std::vector<std::string>& candidates);

}  // namespace mspipe
