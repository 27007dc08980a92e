// `demogym collect` and `demogym evaluate` run as real processes.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "learners/dataset.h"
#include "tests/cli/cli_runner.h"

namespace demogym {
namespace {
namespace fs = std::filesystem;

TEST(CliCollectTest, WritesAMinariDatasetThatReadsBack) {
  const std::string dir = TempPath("dataset");
  fs::remove_all(dir);
  const CliResult result = RunCli(
      "collect CartPoleSwingUp-v0 --teacher bangbang-pd --episodes 3 --duration 2 "
      "--sensor-noise-deg 1 --actuator-noise-power 0.1 --seed 5 --out " +
      dir + " --json");
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.err.find("demonstrate: 3/3 episodes"), std::string::npos) << result.err;
  const nlohmann::json summary = nlohmann::json::parse(result.out);
  EXPECT_EQ(summary["episodes"], 3);
  EXPECT_EQ(summary["total_steps"], 600);
  const Dataset d = ReadDataset(dir);
  ASSERT_EQ(d.episodes.size(), 3u);
  EXPECT_EQ(d.env_id, "CartPoleSwingUp-v0");
  EXPECT_EQ(d.dataset_id, "demogym/cartpoleswingup-bangbang-pd-v0");
  EXPECT_EQ(d.provenance["teacher"], "bangbang-pd");
  EXPECT_EQ(d.provenance["env_options"]["sensor_noise_deg"], 1.0);
  for (int i = 0; i < 3; ++i) {
    const Trajectory& t = d.episodes[i];
    EXPECT_EQ(t.seed, 5u + i);
    EXPECT_EQ(t.observations.rows(), 201);
    EXPECT_EQ(t.actions.rows(), 200);
    EXPECT_EQ(t.controller_actions.rows(), 201);
    // applied = teacher + held disturbance: they differ, by the same amount for 1 s
    EXPECT_NE(t.actions(0, 0), t.controller_actions(0, 0));
    EXPECT_NEAR(t.actions(50, 0) - t.controller_actions(50, 0),
                t.actions(0, 0) - t.controller_actions(0, 0), 1e-9);
  }
  // the same command again gives the same data
  const std::string twin = TempPath("dataset_twin");
  fs::remove_all(twin);
  ASSERT_EQ(RunCli("collect CartPoleSwingUp-v0 --teacher bangbang-pd --episodes 3 --duration 2 "
                   "--sensor-noise-deg 1 --actuator-noise-power 0.1 --seed 5 --out " +
                   twin)
                .exit_code,
            0);
  const Dataset e = ReadDataset(twin);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(d.episodes[i].observations, e.episodes[i].observations);
    EXPECT_EQ(d.episodes[i].actions, e.episodes[i].actions);
  }
  fs::remove_all(dir);
  fs::remove_all(twin);
}

TEST(CliCollectTest, BadInputGivesClearErrors) {
  const std::string base = "collect CartPoleSwingUp-v0 --episodes 1 --duration 1 ";
  const std::string out = " --out " + TempPath("bad");
  CliResult r = RunCli(base + "--teacher no-such" + out);
  EXPECT_EQ(r.exit_code, 2);  // an unknown name is bad usage
  EXPECT_NE(r.err.find("unknown teacher 'no-such'"), std::string::npos) << r.err;
  r = RunCli(base + "--teacher energy-lqr" + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("drives CartPoleSwingUpHome-v0"), std::string::npos) << r.err;
  r = RunCli("collect CartPoleSwingUp-v0 --teacher bangbang-pd --episodes 0" + out);
  EXPECT_EQ(r.exit_code, 2);
  r = RunCli("collect CartPoleSwingUp-v0 --teacher bangbang-pd --episodes 1 --duration 0" + out);
  EXPECT_EQ(r.exit_code, 2);
  r = RunCli("collect CartPoleSwingUp-v0 --teacher bangbang-pd --episodes 100001" + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("at most 100000"), std::string::npos) << r.err;
  // beyond the server's per-request limit the client splits the job
  r = RunCli("collect CartPoleSwingUp-v0 --teacher bangbang-pd --episodes 300 --duration 0.05" +
             out + " --json");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["episodes"], 300);
  // a folder that cannot be made (a file is in the way): a failure naming it
  const std::string file = TempPath("bad_file");
  std::ofstream(file) << "x";
  r = RunCli(base + "--teacher bangbang-pd --out " + file + "/dataset");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("cannot create the folder " + file), std::string::npos) << r.err;
  fs::remove(file);
  fs::remove_all(TempPath("bad"));
}

TEST(CliCollectTest, KilledMidwayLeavesThePreviousDataset) {
  const std::string dir = TempPath("killed");
  fs::remove_all(dir);
  ASSERT_EQ(RunCli("collect CartPoleSwingUp-v0 --teacher bangbang-pd --episodes 1 --duration 1 "
                   "--out " +
                   dir)
                .exit_code,
            0);
  const Dataset before = ReadDataset(dir);
  // a long job replacing it (--force) as a real process, killed while it runs
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const std::string out = "--out=" + dir;
    execl(DEMOGYM_CLI_PATH, DEMOGYM_CLI_PATH, "collect", "CartPoleSwingUp-v0", "--teacher",
          "bangbang-pd", "--episodes", "64", "--duration", "200", "--force", out.c_str(),
          (char*)nullptr);
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the job finished before it was killed";
  const Dataset after = ReadDataset(dir);
  ASSERT_EQ(after.episodes.size(), 1u);
  EXPECT_EQ(after.episodes[0].observations, before.episodes[0].observations);
  fs::remove_all(dir);
}

TEST(CliEvaluateTest, TeacherOnRandomStartsAsJson) {
  const CliResult r = RunCli(
      "evaluate CartPoleSwingUpHome-v0 --teacher energy-lqr --protocol random:4,7 "
      "--sensor-noise-deg 0.1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["episodes"], 4);
  ASSERT_EQ(j["per_episode"].size(), 4u);
  EXPECT_EQ(j["per_episode"][3]["seed"], 10);
  EXPECT_EQ(j["success_rate"].get<double>(), j["successes"].get<double>() / 4.0);
  const CliResult bad = RunCli("evaluate CartPoleSwingUp-v0 --teacher bangbang-pd --protocol x");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("grid36 or random:N,SEED"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace demogym
