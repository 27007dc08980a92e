// The imitation pipeline against an in-process server, in short versions
// (a few epochs, grid36 only): what results.json records for the report
// (kind, the env's names, grid36 trajectories, the teacher's map).
#include "experiments/imitation.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "envs/common/registry.h"
#include "experiments/builtin_experiments.h"
#include "experiments/registry.h"
#include "tests/experiments/experiment_fixture.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class ImitationTest : public ExperimentFixture {
 protected:
  // A short run of `name` in a fresh directory; checks results.json on disk.
  json RunShort(const std::string& name) {
    const std::string out = (fs::temp_directory_path() /
                             ("demogym_imitation_test_" + std::to_string(getpid()) + "_" + name))
                                .string();
    fs::remove_all(out);
    ExperimentRun run;
    run.epochs = 3;
    run.protocols = {"grid36"};
    run.progress = false;
    const json results = RunExperiment(client_.get(), BuiltinExperiments().Find(name), run, out);
    std::ifstream file(fs::path(out) / "results.json");
    EXPECT_EQ(json::parse(file), results);
    EXPECT_TRUE(fs::exists(fs::path(out) / "policy.json"));
    EXPECT_TRUE(fs::exists(fs::path(out) / "dataset" / "data" / "metadata.json"));
    fs::remove_all(out);
    return results;
  }
};

// Every grid36 episode has (T+1) x state_dim states from its start and
// T x act_dim actions.
void ExpectTrajectories(const json& results, int state_dim, int act_dim) {
  const json& grid = results["evaluations"]["grid36"];
  ASSERT_EQ(grid["per_episode"].size(), 36u);
  for (const json& e : grid["per_episode"]) {
    const json& t = e["trajectory"];
    const int steps = e["steps"];
    ASSERT_EQ(t["states"].size(), static_cast<size_t>(steps + 1));
    ASSERT_EQ(t["actions"].size(), static_cast<size_t>(steps));
    ASSERT_EQ(t["states"][0].size(), static_cast<size_t>(state_dim));
    ASSERT_EQ(t["actions"][0].size(), static_cast<size_t>(act_dim));
    for (int i = 0; i < state_dim; ++i) {
      const double start = e["initial_state"][i];
      EXPECT_NEAR(t["states"][0][i].get<double>(), start, 1e-6 * std::abs(start) + 1e-12);
    }
  }
}

TEST_F(ImitationTest, CartPoleRecordsKindNamesTrajectoriesAndTheTeachersMap) {
  const json results = RunShort("cartpole-t1-e3");
  EXPECT_EQ(results["kind"], "imitation");
  EXPECT_EQ(results["source"], "source 001");
  EXPECT_EQ(results["row"]["epochs"], 3);
  EXPECT_EQ(results["env"]["state_names"], json({"x", "x_dot", "theta", "theta_dot"}));
  EXPECT_EQ(results["env"]["dt"], 0.01);
  EXPECT_EQ(results["env"]["options"]["sensor_noise_deg"], 1.0);  // as evaluated
  EXPECT_EQ(results["env"]["options"]["success_window_s"], 10.0);
  ExpectTrajectories(results, 4, 1);
  const json& map = results["teacher_map"];
  EXPECT_EQ(map["teacher"], "bangbang-pd");
  EXPECT_EQ(map["x"]["name"], "theta");
  ASSERT_EQ(map["x"]["values"].size(), 121u);
  EXPECT_EQ(map["x"]["values"].front(), 0.0);
  EXPECT_EQ(map["x"]["values"].back(), 2 * M_PI);
  EXPECT_EQ(map["y"]["values"].size(), 81u);
  EXPECT_EQ(map["state"], json({{"x", 0.0}, {"x_dot", 0.0}}));
  ASSERT_EQ(map["values"].size(), 81u);
  ASSERT_EQ(map["values"][0].size(), 121u);
  // hanging (theta = pi): the swing-up pushes along theta_dot, odd in theta_dot
  const double up = map["values"][80][60], down = map["values"][0][60];
  EXPECT_GT(up, 0.0);
  EXPECT_EQ(up, -down);
}

TEST_F(ImitationTest, MuscleMapsAtTheDemonstrationsStartPressures) {
  const json results = RunShort("muscle-bc");
  EXPECT_EQ(results["env"]["state_names"], json({"theta", "theta_dot", "p1", "p2", "theta_ref"}));
  ExpectTrajectories(results, 5, 1);
  const json& map = results["teacher_map"];
  EXPECT_EQ(map["teacher"], "muscle-pid");
  EXPECT_EQ(map["x"]["name"], "theta");
  EXPECT_EQ(map["y"]["name"], "theta_dot");
  EXPECT_EQ(map["state"]["theta_ref"], 0.0);
  EXPECT_EQ(map["state"]["p1"], map["state"]["p2"]);
  EXPECT_GT(map["state"]["p1"].get<double>(), 0.0);
  for (const json& row : map["values"]) {
    for (const json& u : row) EXPECT_LE(std::abs(u.get<double>()), 1.0);
  }
}

// flexarm-bc's features (the env's filter estimate and the targets) through
// the whole pipeline, in a short version (2 demonstrations and 36
// evaluations of 30 steps, 2 epochs): the policy file records the
// observe_estimate convention and the server runs it.
TEST_F(ImitationTest, FlexArmEstimateInputsRunThroughThePipeline) {
  ImitationSpec s;
  s.env_id = "FlexArm-v0";
  s.teacher = "flex-lqg";
  s.env_options = {{"task", std::string("reach")}, {"observe_estimate", true}};
  s.eval_duration_s = 0.3;
  s.demos = 2;
  s.demo_duration_s = 0.3;
  s.init = "random";
  s.hidden = {2};
  s.inputs = FlexArmEstimateInputs();
  s.target = "teacher";
  s.goal = 0;
  s.restarts = 1;
  s.teacher_map = {{"theta1", -0.4, 0.4, 3}, {"theta1_dot", -1.0, 1.0, 3}, {}, {}};
  const Experiment e = ImitationExperiment("flexarm-estimate-short", "test", "", "", s);
  const std::string out =
      (fs::temp_directory_path() / ("demogym_flexest_test_" + std::to_string(getpid()))).string();
  fs::remove_all(out);
  fs::create_directories(out);
  ExperimentRun run;
  run.epochs = 2;
  run.protocols = {"grid36"};
  run.progress = false;
  const json results = RunExperiment(client_.get(), e, run, out);
  std::ifstream file(fs::path(out) / "policy.json");
  const json policy = json::parse(file);
  fs::remove_all(out);
  EXPECT_EQ(policy["version"], 1);
  EXPECT_EQ(policy["observation_layout"].size(), 30u);
  EXPECT_EQ(policy["observation_layout"].front(), "theta1_error_est");
  EXPECT_EQ(policy["observation_layout"].back(), "theta2_target");
  EXPECT_EQ(policy["layer_sizes"], json({30, 2, 2}));
  EXPECT_EQ(policy["observation_options"]["observe_estimate"], true);
  const json& grid = results["evaluations"]["grid36"]["per_episode"];
  ASSERT_EQ(grid.size(), 36u);
  for (const json& episode : grid) EXPECT_EQ(episode["steps"], 30);
}

}  // namespace
}  // namespace demogym
