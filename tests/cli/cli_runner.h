// Runs the built `demogym` CLI as a real process for the CLI tests.
#ifndef DEMOGYM_TESTS_CLI_CLI_RUNNER_H_
#define DEMOGYM_TESTS_CLI_CLI_RUNNER_H_

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace demogym {

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline std::string ReadFile(const std::string& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

inline std::string TempPath(const std::string& name) {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir != nullptr ? dir : "/tmp") + "/demogym_cli_test_" +
         std::to_string(getpid()) + "_" + name;
}

// Runs `demogym ARGS` and captures stdout, stderr and the exit status.
inline CliResult RunCli(const std::string& args) {
  const std::string err_path = TempPath("stderr");
  const std::string command = std::string(DEMOGYM_CLI_PATH) + " " + args + " 2>" + err_path;
  CliResult result;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) {
    result.out.append(buffer, n);
  }
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.err = ReadFile(err_path);
  std::remove(err_path.c_str());
  return result;
}

}  // namespace demogym

#endif  // DEMOGYM_TESTS_CLI_CLI_RUNNER_H_
