// Runs a program of the project as a user would (through the shell) and captures its output, for
// the command-line tests of every tool.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace cms::testing {

struct CommandResult {
  int exit_code = -1;  // -1 if the program did not exit normally
  std::string output;  // stdout, and stderr unless discarded
};

// Runs `'program' arguments` with stderr merged into the output (or discarded).
inline CommandResult RunProgram(const std::string& program, const std::string& arguments,
                                bool with_stderr = true) {
  const std::string command =
      "'" + program + "' " + arguments + (with_stderr ? " 2>&1" : " 2>/dev/null");
  CommandResult result;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  size_t read;
  while ((read = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0) result.output.append(buffer, read);
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

}  // namespace cms::testing
