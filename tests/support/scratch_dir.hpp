// Scratch folders for tests. Each test process gets its own (the name carries
// the process id, so tests running in parallel never share one), and removes
// them when it exits: a test run leaves nothing behind in the temporary
// folder. Set MSPIPE_KEEP_TEST_DIRS to keep them, to look at a failure.
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace mspipe::testing {

/// An empty folder `<temp>/mspipe-<name>-<pid>`, emptied again on every call
/// with the same name, removed when the process exits.
inline std::filesystem::path scratch_dir(const std::string& name) {
  struct Removal {
    std::vector<std::filesystem::path> dirs;
    ~Removal() {
      if (std::getenv("MSPIPE_KEEP_TEST_DIRS")) return;
      for (const auto& d : dirs) {
        std::error_code ignored;  // a folder a test removed itself is fine
        std::filesystem::remove_all(d, ignored);
      }
    }
  };
  static Removal removal;
  const auto dir = std::filesystem::temp_directory_path() / ("mspipe-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  removal.dirs.push_back(dir);
  return dir;
}

}  // namespace mspipe::testing
