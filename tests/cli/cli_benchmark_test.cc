// `demogym benchmark` and `demogym merge --benchmark` as real processes: a
// one-cell suite file run whole and as two shards, merged to the same
// summary.json bytes (robustness axes included); --no-robustness runs none;
// bad usage and a missing shard are clear errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/cli/cli_runner.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;

constexpr char kTinySuite[] = R"({
 "format": "demogym-benchmark-suite", "name": "tiny-cli", "version": "0.1",
 "seeds": 1, "bootstrap": {"reps": 100, "profile_reps": 20, "seed": 1},
 "learners": [{"name": "bc", "kind": "bc"}],
 "tasks": [{"name": "cartpole-swingup", "env_id": "CartPoleSwingUp-v0", "teacher": "bangbang-pd",
   "env_options": {"sensor_noise_deg": 1.0, "actuator_noise_power": 0.1},
   "init": "fixed", "episode_duration_s": 2,
   "train": {"inputs": ["theta", "theta_dot"], "hidden": [3], "epochs": 3, "restarts": 1},
   "budgets": [150], "protocols": ["grid36"],
   "robustness": {"budget_index": 0, "protocol": "random:2,1",
     "axes": [{"name": "delay", "option": "action_delay_steps", "values": [0, 2]}]}}]})";

TEST(CliBenchmarkTest, ShardsMergeToTheSameSummaryAsOneRun) {
  const fs::path dir = TempPath("benchmark");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string suite = (dir / "tiny.json").string();
  std::ofstream(suite) << kTinySuite;

  const CliResult list = RunCli("benchmark list --suite-file " + suite);
  EXPECT_EQ(list.exit_code, 0) << list.err;
  EXPECT_NE(list.out.find("tiny-cli (version 0.1)"), std::string::npos) << list.out;
  EXPECT_NE(list.out.find("robustness at budget 150 on random:2,1: action_delay_steps {0, 2}"),
            std::string::npos)
      << list.out;

  const std::string whole = (dir / "whole").string();
  const CliResult run = RunCli("benchmark run --suite-file " + suite + " --out " + whole);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("| cartpole-swingup | bc | 150 |"), std::string::npos) << run.out;
  EXPECT_TRUE(fs::exists(fs::path(whole) / "runs/cartpole-swingup/bc/b150/seed_0/run.json"));
  EXPECT_TRUE(fs::exists(fs::path(whole) / "runs/cartpole-swingup/bc/b150/seed_0/robustness.json"));
  EXPECT_TRUE(fs::exists(fs::path(whole) / "reference/cartpole-swingup.robustness.json"));
  EXPECT_NE(run.out.find("## Robustness"), std::string::npos) << run.out;

  const std::string plain = (dir / "plain").string();
  const CliResult no_axes =
      RunCli("benchmark run --suite-file " + suite + " --no-robustness --out " + plain);
  ASSERT_EQ(no_axes.exit_code, 0) << no_axes.err;
  EXPECT_FALSE(
      fs::exists(fs::path(plain) / "runs/cartpole-swingup/bc/b150/seed_0/robustness.json"));
  EXPECT_EQ(no_axes.out.find("## Robustness"), std::string::npos) << no_axes.out;

  std::string parts;
  for (int i = 0; i < 2; ++i) {
    const std::string part = (dir / ("part" + std::to_string(i))).string();
    const CliResult r = RunCli("benchmark run --suite-file " + suite + " --shard " +
                               std::to_string(i) + "/2 --out " + part);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_FALSE(fs::exists(fs::path(part) / "summary.json"));
    parts += " " + part;
  }
  const CliResult missing =
      RunCli("merge --benchmark --out " + (dir / "bad").string() + " " + (dir / "part0").string());
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("shard 1/2 is missing"), std::string::npos) << missing.err;

  const std::string merged = (dir / "merged").string();
  const CliResult merge = RunCli("merge --benchmark --out " + merged + parts);
  ASSERT_EQ(merge.exit_code, 0) << merge.err;
  EXPECT_TRUE(ReadFile(merged + "/summary.json") == ReadFile(whole + "/summary.json"));
  EXPECT_FALSE(ReadFile(merged + "/summary.json").empty());

  const CliResult no_out = RunCli("benchmark run --suite-file " + suite);
  EXPECT_EQ(no_out.exit_code, 2);
  EXPECT_NE(no_out.err.find("--out DIR is required"), std::string::npos) << no_out.err;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace demogym
