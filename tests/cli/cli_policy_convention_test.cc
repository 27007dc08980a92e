// A policy carries its observation convention (docs/design.md §7.4): train
// records the collect's angle_wrap, evaluate and dagger apply it, a
// conflicting option is bad usage naming both values and the policy file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/cli/cli_runner.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// evaluate --json's per-episode outcomes (the states reached depend on every action)
json Outcomes(const CliResult& r) {
  const json j = json::parse(r.out);
  json out = json::array();
  for (const json& e : j["per_episode"]) {
    out.push_back({e["success"], e["steps"], e["total_reward"], e["final_window_mean"]});
  }
  return out;
}

class CliPolicyConventionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    data_ = TempPath("convention_data");
    policy_ = TempPath("convention_policy.json");
    fs::remove_all(data_);
    // demonstrations with theta observed in (-pi, pi], a small net on them
    const CliResult c = RunCli(
        "collect CartPoleSwingUp-v0 --teacher bangbang-pd --episodes 2 --duration 4 "
        "--sensor-noise-deg 1 --option angle_wrap=pi --out " +
        data_);
    ASSERT_EQ(c.exit_code, 0) << c.err;
    const CliResult t = RunCli("train " + data_ +
                               " --hidden 3 --epochs 20 --inputs theta,theta_dot --out " + policy_);
    ASSERT_EQ(t.exit_code, 0) << t.err;
  }
  void TearDown() override {
    fs::remove_all(data_);
    fs::remove(policy_);
    fs::remove(TempPath("convention_old.json"));
    fs::remove_all(TempPath("convention_dagger"));
  }

  std::string data_, policy_;
};

constexpr char kEvaluate[] =
    "evaluate CartPoleSwingUp-v0 --protocol random:4,3 --duration 3 --json --policy ";

TEST_F(CliPolicyConventionTest, TrainRecordsEvaluateAppliesAndRefusesConflicts) {
  // the policy file records the collect's angle_wrap (and only the convention, not the noise)
  std::ifstream in(policy_);
  json doc = json::parse(in);
  EXPECT_EQ(doc["observation_options"], json({{"angle_wrap", "pi"}})) << doc.dump();

  // without the option = with it
  const CliResult implicit = RunCli(kEvaluate + policy_);
  ASSERT_EQ(implicit.exit_code, 0) << implicit.err;
  const CliResult explicit_pi = RunCli(kEvaluate + policy_ + " --option angle_wrap=pi");
  ASSERT_EQ(explicit_pi.exit_code, 0) << explicit_pi.err;
  EXPECT_EQ(Outcomes(implicit), Outcomes(explicit_pi));

  // the same policy without its record (a file of an older build) runs under the
  // default [0, 2 pi): other actions, other states, so the record made the difference
  doc.erase("observation_options");
  const std::string old = TempPath("convention_old.json");
  std::ofstream(old) << doc.dump(2);
  const CliResult unrecorded = RunCli(kEvaluate + old);
  ASSERT_EQ(unrecorded.exit_code, 0) << unrecorded.err;
  EXPECT_NE(Outcomes(unrecorded), Outcomes(implicit));
  const CliResult old_two_pi = RunCli(kEvaluate + old + " --option angle_wrap=two_pi");
  ASSERT_EQ(old_two_pi.exit_code, 0) << old_two_pi.err;
  EXPECT_EQ(Outcomes(old_two_pi), Outcomes(unrecorded));

  // a conflicting option: usage error naming both values and the file
  const CliResult conflict = RunCli(kEvaluate + policy_ + " --option angle_wrap=two_pi");
  EXPECT_EQ(conflict.exit_code, 2) << conflict.err;
  EXPECT_NE(conflict.err.find("angle_wrap = \"pi\""), std::string::npos) << conflict.err;
  EXPECT_NE(conflict.err.find("angle_wrap = \"two_pi\""), std::string::npos) << conflict.err;
  EXPECT_NE(conflict.err.find(policy_), std::string::npos) << conflict.err;
  EXPECT_TRUE(conflict.out.empty()) << conflict.out;
}

TEST_F(CliPolicyConventionTest, DaggerRunsUnderItsInitialDataConvention) {
  const std::string out = TempPath("convention_dagger");
  const std::string base =
      "dagger CartPoleSwingUp-v0 --teacher bangbang-pd --rounds 1 --episodes-per-round 1 "
      "--duration 1 --inputs theta,theta_dot --epochs 3 --restarts 1 --validation-episodes 2 "
      "--no-grid36 --json --init-data " +
      data_ + " --out " + out;
  // no option: the initial data's angle_wrap = pi applies, every round's policy records it
  const CliResult r = RunCli(base);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* file : {"policy.json", "round_0/policy.json", "round_1/policy.json"}) {
    std::ifstream in(fs::path(out) / file);
    EXPECT_EQ(json::parse(in)["observation_options"], json({{"angle_wrap", "pi"}})) << file;
  }
  std::ifstream meta(fs::path(out) / "round_1/dataset/data/metadata.json");
  EXPECT_EQ(json::parse(meta)["demogym"]["env_options"]["angle_wrap"], "pi");
  // another angle_wrap than the initial data's: refused before any round
  fs::remove_all(out);
  const CliResult conflict = RunCli(base + " --option angle_wrap=none");
  EXPECT_EQ(conflict.exit_code, 2) << conflict.err;
  EXPECT_NE(conflict.err.find("--init-data"), std::string::npos) << conflict.err;
  EXPECT_NE(conflict.err.find("angle_wrap = \"pi\""), std::string::npos) << conflict.err;
  EXPECT_NE(conflict.err.find("angle_wrap = \"none\""), std::string::npos) << conflict.err;
  EXPECT_FALSE(fs::exists(fs::path(out) / "round_0"));
}

TEST(CliEnvsConventionTest, EnvsListsTheObservationConvention) {
  const CliResult r = RunCli("envs --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::map<std::string, std::vector<std::string>> marked;
  const json listed = json::parse(r.out);
  for (const json& env : listed["envs"]) {
    std::vector<std::string>& names = marked[env["id"].get<std::string>()];
    for (const json& o : env["options"]) {
      if (o["observation_convention"].get<bool>()) names.push_back(o["name"]);
    }
  }
  EXPECT_EQ(marked["CartPoleSwingUp-v0"], std::vector<std::string>({"angle_wrap"}));
  EXPECT_EQ(marked["CartPoleSwingUpHome-v0"], std::vector<std::string>({"angle_wrap"}));
  EXPECT_EQ(marked["FlexArm-v0"], std::vector<std::string>({"accel_units", "observe_deflection",
                                                            "observe_estimate", "task"}));
  EXPECT_TRUE(marked["FurutaSwingUp-v0"].empty());
  EXPECT_TRUE(marked["MuscleArmReach-v0"].empty());
  const CliResult text = RunCli("envs");
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(
      text.out.find("observation convention (a trained policy records these options and "
                    "runs under them): accel_units, observe_deflection, observe_estimate, task"),
      std::string::npos)
      << text.out;
}

}  // namespace
}  // namespace demogym
