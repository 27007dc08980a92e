// The benchmark (experiments/benchmark/): the built-in suite file, the
// averaged ensemble, and a tiny suite (one cart-pole task, one small budget,
// short demonstrations, few epochs) run against an in-process server: label
// budgets counted from the server's episodes, run.json's contents, the
// reference rows, summary.json's statistics against SummarizeCell on the
// same outcomes, and a sharded run merged to the same summary bytes as the
// unsharded run, every cell's run.json byte-identical across the two runs.
#include "experiments/benchmark/benchmark.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/statistics.h"
#include "core/status.h"
#include "experiments/benchmark/cell.h"
#include "experiments/benchmark/suite.h"
#include "learners/mlp_ensemble.h"
#include "tests/experiments/experiment_fixture.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// One task: bangbang-pd from the fixed start, demonstrations of at most 3 s,
// 250 labels, 5 epochs, grid36 only.
json TinySuite() {
  return json::parse(R"({
   "format": "demogym-benchmark-suite", "name": "tiny", "version": "0.1",
   "seeds": 2, "seed_stride": 1000, "primary_protocol": "grid36",
   "bootstrap": {"reps": 200, "profile_reps": 50, "seed": 3},
   "quick": {"budget_index": 0, "seeds": 1, "epochs": 3},
   "learners": [
    {"name": "bc", "kind": "bc"},
    {"name": "dart", "kind": "dart", "probe_fraction": 0.5},
    {"name": "dagger", "kind": "dagger", "init_fraction": 0.4, "rounds": 2,
     "round_duration_s": 1, "round_epochs": 3, "validation_episodes": 3},
    {"name": "bc-ensemble", "kind": "bc-ensemble", "members": 3, "member_restarts": 1}],
   "tasks": [
    {"name": "cartpole-swingup", "env_id": "CartPoleSwingUp-v0", "teacher": "bangbang-pd",
     "env_options": {"sensor_noise_deg": 1.0, "actuator_noise_power": 0.1,
                     "actuator_noise_hold_s": 1.0},
     "init": "fixed", "episode_duration_s": 3,
     "train": {"inputs": ["theta", "theta_dot"], "hidden": [3], "target": "applied",
               "goal": 0, "epochs": 5, "restarts": 1},
     "budgets": [250],
     "protocols": ["grid36"]}]})");
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

json ReadJsonFile(const fs::path& path) { return json::parse(ReadText(path)); }

class BenchmarkTest : public ExperimentFixture {
 protected:
  void SetUp() override {
    ExperimentFixture::SetUp();
    dir_ = fs::temp_directory_path() / ("demogym-benchmark-test-" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    fs::remove_all(dir_);
    ExperimentFixture::TearDown();
  }
  fs::path dir_;
};

TEST(BenchmarkSuiteTest, TheBuiltinSuiteHasItsTasksBudgetsAndLearners) {
  const BenchmarkSuite s = BuiltinSuite("imitation-v1");
  EXPECT_EQ(s.name, "imitation-v1");
  EXPECT_FALSE(s.version.empty());
  ASSERT_EQ(s.tasks.size(), 4u);
  const std::vector<std::string> tasks = {"cartpole-swingup", "cartpole-home", "furuta", "muscle"};
  for (size_t i = 0; i < tasks.size(); ++i) {
    EXPECT_EQ(s.tasks[i].name, tasks[i]);
    EXPECT_EQ(s.tasks[i].budgets.size(), 3u);
    EXPECT_LT(s.tasks[i].budgets.front(), s.tasks[i].budgets.back());
  }
  EXPECT_EQ(s.Task("cartpole-home").env_options.at("angle_wrap"), OptionValue(std::string("pi")));
  EXPECT_EQ(s.Task("cartpole-home").ExecutionOptions().count("actuator_noise_power"), 0u);
  ASSERT_EQ(s.learners.size(), 4u);
  EXPECT_EQ(s.learners[2].name, "dagger");
  // a task's override wins over the learner's parameter
  EXPECT_EQ(s.Parameters(s.Learner("dagger"), s.Task("cartpole-home"))["rounds"], 7);
  EXPECT_EQ(s.Parameters(s.Learner("dagger"), s.Task("furuta"))["rounds"], 3);
}

TEST(BenchmarkSuiteTest, BadSuitesNameTheField) {
  const auto expect = [](json doc, const std::string& field) {
    try {
      ParseSuite(doc, "tiny.json");
      ADD_FAILURE() << "parsed without " << field;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  json doc = TinySuite();
  doc["tasks"][0]["budgets"] = {500, 200};
  expect(doc, "tasks.cartpole-swingup.budgets");
  doc = TinySuite();
  doc["learners"][0]["kind"] = "gail";
  expect(doc, "learners.bc.kind");
  doc = TinySuite();
  doc["tasks"][0]["protocols"] = {"random:10,1"};
  expect(doc, "primary protocol grid36");
  try {
    BuiltinSuite("imitation-v9");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("imitation-v1"), std::string::npos);
  }
}

TEST(MlpEnsembleTest, TheFoldedNetIsTheMembersAverage) {
  std::vector<Mlp> members;
  for (int k = 0; k < 3; ++k) {
    Mlp m({2, 4, 3, 1}, {Activation::kTansig, Activation::kTansig, Activation::kPurelin});
    m.InitializeNguyenWidrow(11 + k);
    Scaling in;
    in.kind = ScalingKind::kMapMinMax;
    in.offset = Eigen::Vector2d(0.3 * k, -1.0);
    in.scale = Eigen::Vector2d(0.5 + k, 2.0);
    m.set_input_scaling(in);
    Scaling out;
    out.kind = ScalingKind::kMapMinMax;
    out.offset = Eigen::VectorXd::Constant(1, 0.1 * k);
    out.scale = Eigen::VectorXd::Constant(1, 0.25 * (k + 1));
    m.set_output_scaling(out);
    members.push_back(m);
  }
  const Mlp ensemble = AverageEnsemble(members);
  EXPECT_EQ(ensemble.layer_sizes(), (std::vector<int>{2, 12, 9, 1}));
  for (const Eigen::Vector2d& x :
       {Eigen::Vector2d(0.1, 0.2), Eigen::Vector2d(-2.0, 3.5), Eigen::Vector2d(5.0, -0.7)}) {
    double mean = 0;
    for (const Mlp& m : members) mean += m.Predict(x)[0] / 3;
    EXPECT_NEAR(ensemble.Predict(x)[0], mean, 1e-12);
  }
  members[1] = Mlp({2, 5, 1}, {Activation::kTansig, Activation::kPurelin});
  EXPECT_THROW(AverageEnsemble(members), Error);
}

TEST_F(BenchmarkTest, EveryLearnerSpendsAtMostItsBudgetCountedFromTheEpisodes) {
  const BenchmarkSuite suite = ParseSuite(TinySuite(), "tiny");
  for (const BenchmarkLearner& learner : suite.learners) {
    SCOPED_TRACE(learner.name);
    BenchmarkCell cell{"cartpole-swingup", learner.name, 0, 250, 0, 0};
    CellRunOptions options;
    options.work_dir = (dir_ / "work").string();
    const json run = RunBenchmarkCell(client_.get(), suite, cell, options).run;
    int counted = 0;
    for (const json& c : run["labels"]["collections"]) counted += c["labels"].get<int>();
    EXPECT_EQ(run["labels"]["used"].get<int>(), counted);
    EXPECT_LE(counted, 250);
    EXPECT_GE(counted, 240);  // the split wastes at most a few labels
    for (const json& c : run["labels"]["collections"]) {
      if (!c.contains("steps")) continue;  // DAgger's rounds: their totals
      int steps = 0;
      for (const json& s : c["steps"]) steps += s.get<int>();
      EXPECT_EQ(steps, c["labels"].get<int>());
    }
    if (learner.kind == "bc") {
      EXPECT_EQ(counted, 250);  // one episode of 250 steps (2.5 s < 3 s)
    }
    if (learner.kind == "dart") {
      ASSERT_EQ(run["labels"]["collections"].size(), 2u);
      EXPECT_EQ(run["labels"]["collections"][0]["labels"], 125);
      EXPECT_GT(run["learner_record"]["pupil_mse"].get<double>(), 0);
      EXPECT_GT(run["labels"]["collections"][1]["actuator_noise_power"].get<double>(), 0.1);
    }
    if (learner.kind == "dagger") {
      EXPECT_EQ(run["labels"]["collections"].size(), 3u);  // round 0 and 2 rounds
    }
    // run.json: every grid36 episode with its start, seed, outcome and steps
    const json& grid = run["evaluations"]["grid36"];
    ASSERT_EQ(grid["per_episode"].size(), 36u);
    int successes = 0;
    for (const json& e : grid["per_episode"]) {
      EXPECT_EQ(e["initial_state"].size(), 4u);
      EXPECT_TRUE(e.contains("seed") && e.contains("steps") && e.contains("success"));
      successes += e["success"].get<bool>();
    }
    EXPECT_EQ(grid["successes"].get<int>(), successes);
    EXPECT_EQ(run["policy"]["env_id"], "CartPoleSwingUp-v0");
  }
  // a budget too small for the DART probe and the rest is refused, naming it
  BenchmarkCell tiny{"cartpole-swingup", "dart", 0, 1, 0, 0};
  EXPECT_THROW(RunBenchmarkCell(client_.get(), suite, tiny, {}), Error);
}

TEST_F(BenchmarkTest, ReferenceRowsZeroActionScoresTheUprightStartOnly) {
  const BenchmarkSuite suite = ParseSuite(TinySuite(), "tiny");
  const json ref = RunReferenceRows(client_.get(), suite.tasks.front());
  const json& grid = ref["protocols"]["grid36"];
  EXPECT_EQ(grid["zero"]["successes"], 1);  // theta0 = 0: upright at rest
  EXPECT_EQ(grid["zero"]["episodes"], 36);
  EXPECT_TRUE(grid["zero"]["per_episode"][0]["success"].get<bool>());
  EXPECT_GE(grid["teacher"]["successes"].get<int>(), 35);
  EXPECT_LE(grid["random"]["successes"].get<int>(), 2);
  // the random row is seeded: the same again
  EXPECT_EQ(RunReferenceRows(client_.get(), suite.tasks.front())["protocols"]["grid36"]["random"],
            grid["random"]);
}

TEST_F(BenchmarkTest, SummaryStatisticsShardsAndReruns) {
  const BenchmarkSuite suite = ParseSuite(TinySuite(), "tiny");
  BenchmarkSelection selection;
  selection.learners = {"bc", "dart"};
  BenchmarkRunOptions options;
  options.progress = false;
  options.command_line = "test";
  const fs::path whole = dir_ / "whole";
  const json summary = RunBenchmark(client_.get(), suite, selection, options, whole.string());
  ASSERT_TRUE(fs::exists(whole / "summary.md"));
  EXPECT_EQ(summary["selection"]["seeds"], 2);

  // the per-cell statistics are SummarizeCell's on the runs' outcomes
  ASSERT_EQ(summary["cells"].size(), 2u);
  for (const json& c : summary["cells"]) {
    std::vector<int> successes, episodes;
    for (int seed : {0, 1000}) {
      const json run =
          ReadJsonFile(whole / "runs" / "cartpole-swingup" / c["learner"].get<std::string>() /
                       "b250" / ("seed_" + std::to_string(seed)) / "run.json");
      EXPECT_EQ(run["seed"], seed);
      successes.push_back(run["evaluations"]["grid36"]["successes"]);
      episodes.push_back(run["evaluations"]["grid36"]["episodes"]);
    }
    BootstrapOptions boot;
    boot.reps = 200;
    boot.seed = 3;
    const CellSummary s = SummarizeCell(successes, episodes, boot);
    const json& p = c["protocols"]["grid36"];
    EXPECT_EQ(p["successes"].get<std::vector<int>>(), successes);
    EXPECT_EQ(p["mean"].get<double>(), s.mean);
    EXPECT_EQ(p["iqm"].get<double>(), s.iqm);
    EXPECT_EQ(p["mean_ci"][0].get<double>(), s.mean_ci.low);
    EXPECT_EQ(p["mean_ci"][1].get<double>(), s.mean_ci.high);
    EXPECT_EQ(p["wilson95"][0].get<double>(), s.wilson95.low);
    // normalised by the reference rows: (rate - 1/36) / (teacher - 1/36)
    const json ref = ReadJsonFile(whole / "reference" / "cartpole-swingup.json");
    const double zero = ref["protocols"]["grid36"]["zero"]["success_rate"];
    const double teacher = ref["protocols"]["grid36"]["teacher"]["success_rate"];
    EXPECT_DOUBLE_EQ(p["normalised"][0].get<double>(),
                     (successes[0] / 36.0 - zero) / (teacher - zero));
  }
  EXPECT_EQ(summary["probability_of_improvement"].size(), 2u);  // bc vs dart, dart vs bc
  const double poi = summary["probability_of_improvement"][0]["point"];
  EXPECT_NEAR(poi + summary["probability_of_improvement"][1]["point"].get<double>(), 1.0, 1e-12);

  // two shards, merged: the same summary bytes; every run.json the same bytes
  std::vector<std::string> parts;
  for (int i = 0; i < 2; ++i) {
    BenchmarkRunOptions shard = options;
    shard.shard_index = i;
    shard.shard_count = 2;
    const fs::path part = dir_ / ("part" + std::to_string(i));
    EXPECT_TRUE(RunBenchmark(client_.get(), suite, selection, shard, part.string()).is_null());
    EXPECT_FALSE(fs::exists(part / "summary.json"));
    parts.push_back(part.string());
  }
  EXPECT_THROW(MergeBenchmarkParts({parts[0]}, (dir_ / "bad").string(), "test"), Error);
  const fs::path merged = dir_ / "merged";
  MergeBenchmarkParts(parts, merged.string(), "test");
  EXPECT_TRUE(ReadText(merged / "summary.json") == ReadText(whole / "summary.json"));
  int compared = 0;
  for (const auto& entry : fs::recursive_directory_iterator(whole / "runs")) {
    if (entry.path().filename() != "run.json") continue;
    const fs::path relative = fs::relative(entry.path(), whole);
    EXPECT_TRUE(ReadText(merged / relative) == ReadText(entry.path())) << relative;
    ++compared;
  }
  EXPECT_EQ(compared, 4);
}

}  // namespace
}  // namespace demogym
