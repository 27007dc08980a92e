// The CLI's help conventions (docs/design.md §9 "Help"): --version on both
// programs, `help CMD` = `CMD --help`, short usage errors, a default for
// every flag, the common flags in `demogym --help`, unknown names as bad
// usage, and training progress that names its restart at most once a second.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/cli/cli_runner.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;

const char* const kCommands[] = {"envs",       "rollout", "collect", "train", "evaluate", "dagger",
                                 "experiment", "sysid",   "merge",   "bench", "keygen"};

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream in(text);
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

// Runs a program (not the CLI) and returns its stdout; *exit_code its status.
std::string RunProgram(const std::string& command, int* exit_code) {
  std::string out;
  FILE* pipe = popen((command + " 2>/dev/null").c_str(), "r");
  if (pipe == nullptr) return out;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) out.append(buffer, n);
  const int status = pclose(pipe);
  *exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

TEST(CliHelpTest, VersionOnBothProgramsNamesProjectAndProtocolVersions) {
  const CliResult cli = RunCli("--version");
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  EXPECT_NE(cli.out.find(std::string("demogym ") + DEMOGYM_PROJECT_VERSION), std::string::npos)
      << cli.out;
  EXPECT_NE(cli.out.find("protocol version 1"), std::string::npos) << cli.out;
  EXPECT_EQ(Lines(cli.out).size(), 1u) << cli.out;

  int status = -1;
  const std::string server = RunProgram(std::string(DEMOGYM_SERVER_PATH) + " --version", &status);
  EXPECT_EQ(status, 0);
  EXPECT_NE(server.find(std::string("demogym-server ") + DEMOGYM_PROJECT_VERSION),
            std::string::npos)
      << server;
  EXPECT_NE(server.find("protocol version 1"), std::string::npos) << server;
}

TEST(CliHelpTest, HelpCommandPrintsExactlyTheCommandsHelp) {
  for (const char* command : kCommands) {
    const CliResult help = RunCli(std::string("help ") + command);
    const CliResult flag = RunCli(std::string(command) + " --help");
    ASSERT_EQ(help.exit_code, 0) << command << help.err;
    ASSERT_EQ(flag.exit_code, 0) << command << flag.err;
    EXPECT_EQ(help.out, flag.out) << command;
    EXPECT_EQ(help.out.rfind(std::string("usage: demogym ") + command, 0), 0u) << help.out;
  }
  EXPECT_EQ(RunCli("help no-such-command").exit_code, 2);
}

TEST(CliHelpTest, AUsageErrorPrintsItsLineAndWhereTheHelpIs) {
  const std::pair<std::string, std::string> cases[] = {
      {"train", "train somewhere --hidden"},
      {"train", "train somewhere --hidden 5"},
      {"collect", "collect CartPoleSwingUp-v0 --teacher bangbang-pd --episodes 0 --out x"},
      {"rollout", "rollout CartPoleSwingUp-v0 --steps abc"},
      {"envs", "envs --no-such-flag"},
  };
  for (const auto& [command, args] : cases) {
    const CliResult r = RunCli(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_LE(Lines(r.err).size(), 3u) << args << "\n" << r.err;
    EXPECT_NE(r.err.find("see 'demogym " + command + " --help'"), std::string::npos) << args << "\n"
                                                                                     << r.err;
    EXPECT_EQ(r.err.find("usage:"), std::string::npos) << args << "\n" << r.err;
  }
  const CliResult unknown = RunCli("no-such-command");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("see 'demogym --help'"), std::string::npos) << unknown.err;
}

// The flags of the usage lines (the text before the first blank line) and
// the described entries ("  --flag ..." lines and their indented
// continuation): every flag of the usage has an entry that names a default
// or says it is required, except the common ones, which `demogym --help`
// describes.
TEST(CliHelpTest, EveryFlagShowsItsDefault) {
  const std::regex flag_pattern("--[a-z0-9][a-z0-9-]*");
  const std::set<std::string> common = {
      "--endpoint", "--timeout",          "--tries",           "--json", "--threads",
      "--help",     "--curve-server-key", "--curve-secret-key"};
  const auto entries = [&](const std::string& help) {
    // flag -> the text of its entry
    std::map<std::string, std::string> described;
    std::vector<std::string> current;
    std::string text;
    const auto close = [&] {
      for (const std::string& f : current) described[f] += text;
      current.clear();
      text.clear();
    };
    for (const std::string& line : Lines(help)) {
      if (line.rfind("  --", 0) == 0) {
        close();
        for (std::sregex_iterator it(line.begin(), line.end(), flag_pattern), end; it != end;
             ++it) {
          current.push_back(it->str());
        }
        text = line + "\n";
      } else if (!current.empty() && line.rfind("   ", 0) == 0) {
        text += line + "\n";
      } else {
        close();
      }
    }
    close();
    return described;
  };
  const auto states_default = [](const std::string& text) {
    return text.find("default") != std::string::npos || text.find("required") != std::string::npos;
  };

  const CliResult top = RunCli("--help");
  ASSERT_EQ(top.exit_code, 0);
  const auto top_entries = entries(top.out);
  for (const std::string& flag : common) {
    ASSERT_TRUE(top_entries.count(flag) > 0) << flag << " not in demogym --help\n" << top.out;
    EXPECT_TRUE(states_default(top_entries.at(flag))) << flag << ": " << top_entries.at(flag);
  }

  for (const char* command : kCommands) {
    const CliResult r = RunCli(std::string(command) + " --help");
    ASSERT_EQ(r.exit_code, 0);
    const std::string synopsis = r.out.substr(0, r.out.find("\n\n"));
    // no flag description glued onto a usage line
    EXPECT_EQ(synopsis.find("worker threads"), std::string::npos) << command << "\n" << synopsis;
    const auto described = entries(r.out);
    for (std::sregex_iterator it(synopsis.begin(), synopsis.end(), flag_pattern), end; it != end;
         ++it) {
      const std::string flag = it->str();
      if (common.count(flag) > 0) continue;
      ASSERT_TRUE(described.count(flag) > 0) << command << ": " << flag << " is not described";
      EXPECT_TRUE(states_default(described.at(flag)))
          << command << ": " << flag << " shows no default:\n"
          << described.at(flag);
    }
  }
  // the defaults that were missing
  const CliResult train = RunCli("train --help");
  for (const char* text : {"--epochs E        LM epochs of each restart (default 500)",
                           "(default applied)", "(default 1)"}) {
    EXPECT_NE(train.out.find(text), std::string::npos) << text << "\n" << train.out;
  }
  EXPECT_NE(RunCli("evaluate --help").out.find("(default grid36)"), std::string::npos);
  // scripts/slurm/*.sbatch pass --threads when the command's help names it
  for (const char* command : {"collect", "evaluate", "experiment"}) {
    EXPECT_NE(RunCli(std::string(command) + " --help").out.find("--threads"), std::string::npos)
        << command;
  }
}

TEST(CliHelpTest, UnknownEnvOrTeacherIsBadUsage) {
  CliResult r = RunCli("rollout NoSuchEnv-v0 --json");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("unknown env id 'NoSuchEnv-v0'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("see 'demogym rollout --help'"), std::string::npos) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["error"]["code"], "NOT_FOUND") << r.out;

  const std::string out = TempPath("unknown_names");
  r = RunCli("collect NoSuchEnv-v0 --teacher bangbang-pd --episodes 1 --out " + out);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = RunCli("evaluate CartPoleSwingUp-v0 --teacher no-such-teacher --protocol random:1,1");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("unknown teacher 'no-such-teacher'"), std::string::npos) << r.err;
  fs::remove_all(out);
  fs::remove_all(out + ".journal");
}

TEST(CliHelpTest, TrainProgressNamesTheRestartAtMostOnceASecond) {
  const std::string data = TempPath("progress_data");
  fs::remove_all(data);
  ASSERT_EQ(RunCli("collect CartPoleSwingUp-v0 --teacher bangbang-pd --episodes 2 --duration 20 "
                   "--init random --out " +
                   data)
                .exit_code,
            0);
  const std::string policy = TempPath("progress_policy.json");
  const std::string train = "train " + data + " --hidden 8 --restarts 3 --force --out " + policy;
  const auto start = std::chrono::steady_clock::now();
  const CliResult r = RunCli(train + " --epochs 200");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> progress;
  for (const std::string& line : Lines(r.err)) {
    if (line.rfind("train: restart ", 0) == 0) progress.push_back(line);
  }
  // at most one a second plus the last epoch of each of the 3 restarts
  EXPECT_LE(static_cast<double>(progress.size()), seconds + 1 + 3) << r.err;
  for (const char* restart : {"restart 1/3 epoch ", "restart 2/3 epoch ", "restart 3/3 epoch "}) {
    EXPECT_NE(r.err.find(restart), std::string::npos) << restart << "\n" << r.err;
  }
  EXPECT_NE(r.err.find("/200 mse "), std::string::npos) << r.err;

  const CliResult quiet = RunCli(train + " --epochs 20 --quiet");
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_EQ(quiet.err.find("train: restart"), std::string::npos) << quiet.err;
  fs::remove_all(data);
  fs::remove(policy);
}

TEST(CliHelpTest, TrainWithoutEpochsRunsTheDefault500) {
  const std::string data = TempPath("default_epochs_data");
  fs::remove_all(data);
  ASSERT_EQ(RunCli("collect CartPoleSwingUp-v0 --teacher bangbang-pd --episodes 1 --duration 0.5 "
                   "--out " +
                   data)
                .exit_code,
            0);
  const std::string policy = TempPath("default_epochs_policy.json");
  fs::remove(policy);
  const CliResult r = RunCli("train " + data + " --hidden 2 --out " + policy);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("restart 1/1 epoch 0/500 "), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(policy));
  fs::remove_all(data);
  fs::remove(policy);
}

}  // namespace
}  // namespace demogym
