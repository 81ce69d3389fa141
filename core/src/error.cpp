#include "mspipe/error.hpp"

#include "mspipe/version.hpp"

namespace mspipe {

namespace {
std::string data_message(const std::string& file, int line, const std::string& reason) {
  if (line > 0) return file + ":" + std::to_string(line) + ": " + reason;
  return file + ": " + reason;
}
}  // namespace

Error::Error(const std::string& what) : std::runtime_error(what) {}
Error::~Error() = default;
ConfigError::ConfigError(const std::string& what) : Error(what) {}
ConfigError::~ConfigError() = default;
DataError::DataError(const std::string& file, int line, const std::string& reason)
    : Error(data_message(file, line, reason)), file_(file), line_(line), reason_(reason) {}
DataError::DataError(const std::string& file, const std::string& reason) : DataError(file, 0, reason) {}
DataError::~DataError() = default;
PluginError::PluginError(const std::string& what) : Error(what) {}
PluginError::~PluginError() = default;
PluginConflictError::PluginConflictError(const std::string& what) : PluginError(what) {}
PluginConflictError::~PluginConflictError() = default;
UsageError::UsageError(const std::string& what) : Error(what) {}
UsageError::~UsageError() = default;

int core_abi_version() { return MSPIPE_ABI_VERSION; }
const char* core_build_fingerprint() { return MSPIPE_BUILD_FINGERPRINT; }

}  // namespace mspipe
