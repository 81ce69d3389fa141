// Running a command line from a test, as a user's shell would, and reading
// what it printed and how it exited (the mspipe command in CLI and pipeline
// tests).
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace mspipe::testing {

struct CommandResult {
  int code = -1;       ///< exit code; -1 when it did not exit normally (a signal) or could not start
  std::string output;  ///< what it printed (with `2>&1` in the command: both streams)
};

/// `s` in single quotes for /bin/sh, whatever it holds.
inline std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// Runs `command` through /bin/sh and collects its standard output.
inline CommandResult run_command(const std::string& command) {
  CommandResult r;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) r.output.append(buf, n);
  const int status = ::pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace mspipe::testing
