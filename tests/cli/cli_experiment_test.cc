// `demogym experiment` as a real process: --list lists every registered
// experiment, unknown names fail, and a short imitation run prints its row
// and writes results.json with its kind and the grid36 trajectories.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "experiments/registry.h"
#include "tests/cli/cli_runner.h"

namespace demogym {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

TEST(CliExperimentTest, ListListsEveryRegisteredExperiment) {
  const CliResult r = RunCli("experiment --list");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  size_t lines = 0;
  for (char c : r.out) lines += c == '\n';
  EXPECT_EQ(lines, BuiltinExperiments().experiments().size());
  for (const Experiment& e : BuiltinExperiments().experiments()) {
    EXPECT_NE(r.out.find(e.name + "  " + ListLine(e) + "\n"), std::string::npos) << e.name;
  }
}

TEST(CliExperimentTest, UnknownExperimentIsBadUsageAndNamesTheKnownOnes) {
  const CliResult r = RunCli("experiment no-such-experiment --out " + TempPath("none"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cartpole-t1-e1"), std::string::npos) << r.err;
  EXPECT_EQ(RunCli("experiment").exit_code, 2);
}

TEST(CliExperimentTest, ShortImitationRunPrintsItsRowAndRecordsKindAndTrajectories) {
  const std::string out = TempPath("t1_e3");
  fs::remove_all(out);
  const CliResult r = RunCli("experiment cartpole-t1-e3 --epochs 3 --json --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json line = json::parse(r.out);
  EXPECT_EQ(line["experiment"], "cartpole-t1-e3");
  EXPECT_EQ(line["seed_result"], "36/36");
  EXPECT_EQ(line["out"], out);
  EXPECT_EQ(line["row"]["epochs"], 3);
  for (const char* key : {"grid36", "random:100,7", "final_mse", "train_seconds_per_restart"}) {
    EXPECT_TRUE(line.contains(key)) << key;
  }
  const json results = json::parse(ReadFile(out + "/results.json"));
  EXPECT_EQ(results["kind"], "imitation");
  EXPECT_EQ(results["row"], line["row"]);
  const json& grid = results["evaluations"]["grid36"]["per_episode"];
  ASSERT_EQ(grid.size(), 36u);
  EXPECT_EQ(grid[0]["trajectory"]["states"].size(), grid[0]["steps"].get<size_t>() + 1);
  EXPECT_TRUE(results.contains("teacher_map"));
  fs::remove_all(out);
}

}  // namespace
}  // namespace demogym
