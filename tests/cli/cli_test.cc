// The `demogym` CLI run as a real process (embedded server).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "envs/cartpole_reference.h"
#include "tests/cli/cli_runner.h"

namespace demogym {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(CliTest, EnvsJsonListsBothEnvs) {
  const CliResult result = RunCli("envs --json");
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const nlohmann::json json = nlohmann::json::parse(result.out);
  ASSERT_TRUE(json.contains("envs"));
  ASSERT_TRUE(json.contains("limits"));
  bool swing_up = false;
  bool home = false;
  for (const nlohmann::json& env : json["envs"]) {
    const std::string id = env["id"];
    EXPECT_FALSE(env["options"].empty()) << id;
    if (id != "CartPoleSwingUp-v0" && id != "CartPoleSwingUpHome-v0") continue;
    swing_up = swing_up || id == "CartPoleSwingUp-v0";
    home = home || id == "CartPoleSwingUpHome-v0";
    EXPECT_EQ(env["observation_space"]["shape"], nlohmann::json::array({4}));
    EXPECT_EQ(env["action_space"]["high"], nlohmann::json::array({20.0}));
    EXPECT_EQ(env["observation_space"]["names"].size(), 4u);
  }
  EXPECT_TRUE(swing_up);
  EXPECT_TRUE(home);
}

TEST(CliTest, EnvsHumanOutput) {
  const CliResult result = RunCli("envs");
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("CartPoleSwingUp-v0"), std::string::npos);
  EXPECT_NE(result.out.find("max_episode_steps"), std::string::npos);
}

TEST(CliTest, RolloutJsonHangingPendulum) {
  const CliResult result = RunCli(
      "rollout CartPoleSwingUp-v0 --initial-state 0,0,3.0,0 "
      "--constant-action 0 --steps 200 --json");
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const nlohmann::json json = nlohmann::json::parse(result.out);
  EXPECT_EQ(json["env_id"], "CartPoleSwingUp-v0");
  ASSERT_EQ(json["observations"].size(), 201u);
  ASSERT_EQ(json["actions"].size(), 200u);
  ASSERT_EQ(json["rewards"].size(), 200u);
  ASSERT_EQ(json["terminated"].size(), 200u);
  ASSERT_EQ(json["truncated"].size(), 200u);
  EXPECT_DOUBLE_EQ(json["observations"][0][2].get<double>(), 3.0);
  EXPECT_TRUE(json.contains("final_info"));
  // without force and friction the bar swings about pi between 3.0 and
  // 2 pi - 3.0 (noise is off by default)
  for (const nlohmann::json& obs : json["observations"]) {
    const double theta = obs[2];
    EXPECT_GT(theta, 3.0 - 0.01);
    EXPECT_LT(theta, 2.0 * kPi - 3.0 + 0.01);
  }
  for (const nlohmann::json& action : json["actions"]) {
    EXPECT_EQ(action, nlohmann::json::array({0.0}));
  }
}

TEST(CliTest, RolloutMatchesTheSeedEquations) {
  // the CLI's trajectory against RK4 on seed 001 eq. (4.1), every 10 ms
  const CliResult result = RunCli(
      "rollout CartPoleSwingUp-v0 --initial-state 0,0,3.0,0 "
      "--constant-action 0 --steps 200 --json");
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const nlohmann::json json = nlohmann::json::parse(result.out);
  CartPoleParams p;
  Eigen::Vector4d s(0, 0, 3.0, 0);
  double worst_theta = 0, worst_x = 0;
  for (int t = 1; t <= 200; ++t) {
    for (int k = 0; k < 100; ++k) s = CartPoleRk4Step(p, s, 0.0, 1e-4);
    const nlohmann::json& obs = json["observations"][t];
    worst_x = std::max(worst_x, std::abs(obs[0].get<double>() - s[0]));
    worst_theta = std::max(worst_theta, std::abs(obs[2].get<double>() - s[2]));
  }
  EXPECT_LE(worst_theta, 0.03);
  EXPECT_LE(worst_x, 0.01);
}

TEST(CliTest, RolloutHumanOutput) {
  const CliResult result = RunCli("rollout CartPoleSwingUp-v0 --steps 30 --seed 4");
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("30 steps"), std::string::npos) << result.out;
}

TEST(CliTest, RolloutActionsCsv) {
  const std::string path = TempPath("actions.csv");
  {
    std::ofstream file(path);
    file << "F\n";
    for (int t = 0; t < 20; ++t) file << (t % 2 == 0 ? 5 : -5) << "\n";
  }
  CliResult result = RunCli("rollout CartPoleSwingUp-v0 --actions " + path + " --steps 20 --json");
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const nlohmann::json json = nlohmann::json::parse(result.out);
  ASSERT_EQ(json["actions"].size(), 20u);
  EXPECT_EQ(json["actions"][1], nlohmann::json::array({-5.0}));

  // a file shorter than --steps is an error naming the file and the counts
  result = RunCli("rollout CartPoleSwingUp-v0 --actions " + path + " --steps 50");
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find(path), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("20"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("50"), std::string::npos) << result.err;
  std::remove(path.c_str());
}

TEST(CliTest, BadUsageExits2) {
  CliResult result = RunCli("no-such-command");
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_NE(result.err.find("see 'demogym --help'"), std::string::npos) << result.err;

  result = RunCli("envs --no-such-flag");
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_NE(result.err.find("--no-such-flag"), std::string::npos) << result.err;

  result = RunCli("rollout CartPoleSwingUp-v0 --steps abc");
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_NE(result.err.find("--steps"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("see 'demogym rollout --help'"), std::string::npos) << result.err;

  result = RunCli("rollout");
  EXPECT_EQ(result.exit_code, 2);

  result = RunCli("");
  EXPECT_EQ(result.exit_code, 2);
}

TEST(CliTest, UnknownEnvIsBadUsageWithTheServersCode) {
  const CliResult result = RunCli("rollout NoSuchEnv-v0 --json");
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_NE(result.err.find("NOT_FOUND"), std::string::npos) << result.err;
  const nlohmann::json json = nlohmann::json::parse(result.out);
  EXPECT_EQ(json["error"]["code"], "NOT_FOUND");
}

TEST(CliTest, MissingServerExits1) {
  const CliResult result = RunCli("envs --endpoint tcp://127.0.0.1:1 --timeout 0.3");
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("is demogym-server running?"), std::string::npos) << result.err;
}

}  // namespace
}  // namespace demogym
