// The exceptions a stage or the runtime throws. The CLI maps each kind to one
// exit code of the contract (docs/contract.md), so throw the most specific one.
#pragma once

#include <stdexcept>
#include <string>

#include "mspipe/export.hpp"

namespace mspipe {

/// Base of every mspipe error. A plain `Error` (or any other std::exception)
/// escaping a stage at run time is a stage failure: exit 1, node name printed.
class MSPIPE_API Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what);
  ~Error() override;
};

/// A parameter or configuration value that is wrong for the stage (a bad
/// combination the schema could not express). Exit 78.
class MSPIPE_API ConfigError : public Error {
 public:
  explicit ConfigError(const std::string& what);
  ~ConfigError() override;
};

/// Input data that is missing, unreadable or malformed. Exit 65. Name the file
/// and, where there is one, the line: `DataError("rgb.txt", 12, "expected 2 columns")`.
class MSPIPE_API DataError : public Error {
 public:
  DataError(const std::string& file, int line, const std::string& reason);
  DataError(const std::string& file, const std::string& reason);
  ~DataError() override;
  const std::string& file() const { return file_; }
  int line() const { return line_; }  ///< 1-based; 0 when not line-oriented
  const std::string& reason() const { return reason_; }

 private:
  std::string file_;
  int line_ = 0;
  std::string reason_;
};

/// A plugin that cannot be loaded: missing entry, ABI mismatch, duplicate stage
/// types. Exit 69.
class MSPIPE_API PluginError : public Error {
 public:
  explicit PluginError(const std::string& what);
  ~PluginError() override;
};

/// A stage type offered by two plugins: which one a pipeline would get is
/// ambiguous, so unlike a file that cannot be loaded it is never skipped.
class MSPIPE_API PluginConflictError : public PluginError {
 public:
  explicit PluginConflictError(const std::string& what);
  ~PluginConflictError() override;
};

/// Wrong use of the API by stage code (emitting on an undeclared port, reading
/// a parameter with the wrong type). A bug in the stage, reported as a failure.
class MSPIPE_API UsageError : public Error {
 public:
  explicit UsageError(const std::string& what);
  ~UsageError() override;
};

}  // namespace mspipe
