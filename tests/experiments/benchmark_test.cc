// The benchmark (experiments/benchmark/): a tiny suite (tests/experiments/
// tiny_suite.h) run against an in-process server (the suite files and the
// averaged ensemble: benchmark_suite_test.cc): label
// budgets counted from the server's episodes, run.json's contents, the
// reference rows, summary.json's statistics against SummarizeCell on the
// same outcomes, and a sharded run merged to the same summary bytes as the
// unsharded run, every cell's run.json byte-identical across the two runs;
// the robustness axes: suite errors, robustness.json against a direct
// Evaluate with the step's option, axes added to a finished run without
// training, shards, and the robustness score against a hand computation; a
// changed learner recipe runs that learner's cells again and keeps the rest.
#include "experiments/benchmark/benchmark.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "clients/cpp/demonstrations.h"
#include "core/statistics.h"
#include "core/status.h"
#include "experiments/benchmark/cell.h"
#include "experiments/benchmark/suite.h"
#include "experiments/imitation.h"
#include "learners/mlp_ensemble.h"
#include "learners/policy_file.h"
#include "tests/experiments/experiment_fixture.h"
#include "tests/experiments/tiny_suite.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The outcomes of a direct Evaluate of `policy` (null: the task's teacher)
// with the axis step's options, as robustness.json records them.
json DirectStep(Client* client, const BenchmarkTask& task, const BenchmarkAxis& axis, double value,
                const std::shared_ptr<const Policy>& policy) {
  EvaluationJob eval;
  eval.env_id = task.env_id;
  eval.options = task.ExecutionOptions();
  eval.options[axis.option] = value;
  eval.policy = policy;
  if (policy == nullptr) eval.teacher_id = task.teacher;
  eval.protocol = task.robustness.protocol;
  const v1::EvaluateReply r = EvaluateOnServer(client, eval);
  return {{"successes", r.successes()}, {"per_episode", OutcomesToJson(r, 0, 1)}};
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
  // One seed of `learners`, and run options without progress lines.
  static BenchmarkSelection OneSeed(std::vector<std::string> learners) {
    BenchmarkSelection selection;
    selection.learners = std::move(learners);
    selection.seeds = 1;
    return selection;
  }
  static BenchmarkRunOptions Silent() {
    BenchmarkRunOptions options;
    options.progress = false;
    return options;
  }
  fs::path dir_;
};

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

// A task whose options add observation components (FlexArm-v0's
// observe_deflection: w1, w2): DART's probe pupil reads the components the
// data was recorded with, not the default env's.
TEST_F(BenchmarkTest, DartReadsTheObservationItsTaskOptionsMake) {
  json doc = TinySuite();
  doc["tasks"] = json::parse(R"([
    {"name": "flex-excite", "env_id": "FlexArm-v0", "teacher": "bangbang-excite",
     "env_options": {"observe_deflection": true, "actuator_noise_power": 0.001,
                     "actuator_noise_hold_s": 0.1},
     "init": "fixed", "episode_duration_s": 1,
     "train": {"inputs": ["theta1", "w1", "w2"], "hidden": [2], "target": "teacher",
               "goal": 0, "epochs": 3, "restarts": 1},
     "budgets": [200], "protocols": ["random:2,1"]}])");
  doc["primary_protocol"] = "random:2,1";
  const BenchmarkSuite suite = ParseSuite(doc, "tiny-flex");
  BenchmarkCell cell{"flex-excite", "dart", 0, 200, 0, 0};
  CellRunOptions options;
  options.work_dir = (dir_ / "work").string();
  const json run = RunBenchmarkCell(client_.get(), suite, cell, options).run;
  EXPECT_GT(run["learner_record"]["pupil_mse"].get<double>(), 0);
  EXPECT_EQ(run["labels"]["used"], 200);
  EXPECT_EQ(run["evaluations"]["random:2,1"]["per_episode"].size(), 2u);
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
  const BenchmarkSuite suite = ParseSuite(TinyRobustSuite(), "tiny");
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
  // the axes: one robustness.json per cell, the same bytes from the shards
  compared = 0;
  for (const auto& entry : fs::recursive_directory_iterator(whole)) {
    const std::string name = entry.path().filename().string();
    if (name != "robustness.json" && name != "cartpole-swingup.robustness.json") continue;
    const fs::path relative = fs::relative(entry.path(), whole);
    EXPECT_TRUE(ReadText(merged / relative) == ReadText(entry.path())) << relative;
    ++compared;
  }
  EXPECT_EQ(compared, 5);  // 4 cells and the reference rows
  ASSERT_TRUE(summary.contains("robustness"));

  // robustness.json: the policy of run.json on each step, as a direct Evaluate
  // with that option set gives it
  const BenchmarkTask& task = suite.tasks.front();
  const fs::path cell_dir = whole / "runs" / "cartpole-swingup" / "bc" / "b250" / "seed_1000";
  const json run = ReadJsonFile(cell_dir / "run.json");
  const json robust = ReadJsonFile(cell_dir / "robustness.json");
  EXPECT_EQ(robust["learner"], "bc");
  EXPECT_EQ(robust["seed"], 1000);
  EXPECT_EQ(robust["protocol"], "random:4,1");
  const auto policy = std::make_shared<const Policy>(PolicyFromJson(run["policy"]));
  const json ref = ReadJsonFile(whole / "reference" / "cartpole-swingup.robustness.json");
  ASSERT_EQ(robust["axes"].size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    const BenchmarkAxis& axis = task.robustness.axes[k];
    const json& a = robust["axes"][k];
    EXPECT_EQ(a["name"], axis.name);
    EXPECT_EQ(a["option"], axis.option);
    ASSERT_EQ(a["steps"].size(), 2u);
    for (size_t v = 0; v < 2; ++v) {
      SCOPED_TRACE(axis.name + " step " + std::to_string(v));
      const json& step = a["steps"][v];
      EXPECT_EQ(step["value"].get<double>(), axis.values[v]);
      const json direct = DirectStep(client_.get(), task, axis, axis.values[v], policy);
      EXPECT_EQ(step["successes"], direct["successes"]);
      EXPECT_EQ(step["episodes"], 4);
      EXPECT_TRUE(step["per_episode"] == direct["per_episode"]);
      const json teacher = DirectStep(client_.get(), task, axis, axis.values[v], nullptr);
      EXPECT_TRUE(ref["rows"]["teacher"]["axes"][k]["steps"][v]["per_episode"] ==
                  teacher["per_episode"]);
    }
    // the option took effect: the two steps' episodes differ
    EXPECT_FALSE(a["steps"][0]["per_episode"] == a["steps"][1]["per_episode"]) << axis.name;
  }

  // the score against a hand computation, on counts set by hand
  const int counts[2][2][2][2] = {// learner, seed, axis, step: successes of 4
                                  {{{4, 2}, {3, 0}}, {{1, 1}, {4, 4}}},
                                  {{{0, 0}, {2, 2}}, {{4, 3}, {1, 0}}}};
  const char* learners[2] = {"bc", "dart"};
  for (int l = 0; l < 2; ++l) {
    for (int i = 0; i < 2; ++i) {
      const fs::path path = whole / "runs" / "cartpole-swingup" / learners[l] / "b250" /
                            (i == 0 ? "seed_0" : "seed_1000") / "robustness.json";
      json doc = ReadJsonFile(path);
      for (int k = 0; k < 2; ++k) {
        for (int v = 0; v < 2; ++v) {
          doc["axes"][k]["steps"][v]["successes"] = counts[l][i][k][v];
          doc["axes"][k]["steps"][v]["success_rate"] = counts[l][i][k][v] / 4.0;
        }
      }
      std::ofstream(path) << doc.dump();
    }
  }
  const json tampered = BenchmarkSummary(whole.string());
  const json& r = tampered["robustness"]["tasks"]["cartpole-swingup"];
  BootstrapOptions boot;
  boot.reps = 200;
  boot.seed = 3;
  Eigen::MatrixXd both(2, 1);
  for (int l = 0; l < 2; ++l) {
    SCOPED_TRACE(learners[l]);
    const json& x = r["learners"][learners[l]];
    Eigen::MatrixXd per_seed(2, 1);
    for (int i = 0; i < 2; ++i) {
      // mean over the 2 axes of the mean over the 2 steps of successes / 4
      per_seed(i, 0) = ((counts[l][i][0][0] + counts[l][i][0][1]) / 8.0 +
                        (counts[l][i][1][0] + counts[l][i][1][1]) / 8.0) /
                       2;
      EXPECT_NEAR(x["per_seed"][i].get<double>(), per_seed(i, 0), 1e-12);
    }
    EXPECT_NEAR(x["score"].get<double>(), (per_seed(0, 0) + per_seed(1, 0)) / 2, 1e-12);
    const Estimate e = AggregateEstimate(per_seed, Aggregate::kMean, boot);
    EXPECT_EQ(x["score_ci"][0].get<double>(), e.ci.low);
    EXPECT_EQ(x["score_ci"][1].get<double>(), e.ci.high);
    EXPECT_LT(e.ci.low, e.ci.high);
    // the delay axis's curve: the mean over seeds per step
    const json& delay = x["axes"]["delay"];
    EXPECT_NEAR(delay["success_mean"][1].get<double>(),
                (counts[l][0][1][1] + counts[l][1][1][1]) / 8.0, 1e-12);
    EXPECT_NEAR(
        delay["score"].get<double>(),
        (counts[l][0][1][0] + counts[l][0][1][1] + counts[l][1][1][0] + counts[l][1][1][1]) / 16.0,
        1e-12);
    EXPECT_EQ(delay["values"], json({0.0, 3.0}));
    // one task: the across-task mean is the task's score
    EXPECT_NEAR(tampered["robustness"]["across_tasks"][learners[l]]["score"].get<double>(),
                x["score"].get<double>(), 1e-12);
  }
  // bc: 0.5625 and 0.625 per seed; dart: 0.25 and 0.5
  EXPECT_NEAR(r["learners"]["bc"]["score"].get<double>(), 0.59375, 1e-12);
  EXPECT_NEAR(r["learners"]["dart"]["score"].get<double>(), 0.375, 1e-12);
  // the teacher's score from its reference file's counts
  double teacher = 0;
  for (const json& a : ref["rows"]["teacher"]["axes"]) {
    double steps = 0;
    for (const json& step : a["steps"]) steps += step["successes"].get<int>() / 4.0;
    teacher += steps / 2 / 2;
  }
  EXPECT_NEAR(r["reference"]["teacher"]["score"].get<double>(), teacher, 1e-12);
  EXPECT_GT(teacher, 0);
  const std::string md = BenchmarkMarkdown(tampered, "c", "test");
  EXPECT_NE(md.find("| cartpole-swingup | 250 | random:4,1 | 0.59 ["), std::string::npos) << md;
  EXPECT_NE(md.find("| cartpole-swingup | delay | action_delay_steps: 0, 3 |"), std::string::npos)
      << md;
}

TEST_F(BenchmarkTest, AxesAreAddedToAFinishedRunWithoutTraining) {
  const BenchmarkSelection selection = OneSeed({"bc"});
  const BenchmarkRunOptions options = Silent();
  const fs::path out = dir_ / "run";
  const fs::path cell = out / "runs" / "cartpole-swingup" / "bc" / "b250" / "seed_0";
  // a run of the suite before it had axes
  const json before = RunBenchmark(client_.get(), ParseSuite(TinySuite(), "tiny"), selection,
                                   options, out.string());
  EXPECT_FALSE(before.contains("robustness"));
  EXPECT_FALSE(fs::exists(cell / "robustness.json"));
  const std::string run_bytes = ReadText(cell / "run.json");
  const std::string timing_bytes = ReadText(cell / "timing.json");
  const auto run_time = fs::last_write_time(cell / "run.json");

  // --no-robustness with the axes in the suite: still none
  const BenchmarkSuite robust = ParseSuite(TinyRobustSuite(), "tiny");
  BenchmarkSelection off = selection;
  off.robustness = false;
  EXPECT_FALSE(
      RunBenchmark(client_.get(), robust, off, options, out.string()).contains("robustness"));
  EXPECT_FALSE(fs::exists(cell / "robustness.json"));
  // --quick: none either
  BenchmarkSelection quick = selection;
  quick.quick = true;
  EXPECT_FALSE(ResolveSelection(robust, quick).robustness);

  // the same cells with the axes: run.json kept (not trained again), the
  // axes run from its policy
  const json after = RunBenchmark(client_.get(), robust, selection, options, out.string());
  EXPECT_EQ(ReadText(cell / "run.json"), run_bytes);
  EXPECT_TRUE(fs::last_write_time(cell / "run.json") == run_time);
  const json timing = ReadJsonFile(cell / "timing.json");
  EXPECT_EQ(timing["seconds"], json::parse(timing_bytes)["seconds"]);
  EXPECT_TRUE(timing.contains("robustness_seconds"));
  ASSERT_TRUE(fs::exists(cell / "robustness.json"));
  ASSERT_TRUE(fs::exists(out / "reference" / "cartpole-swingup.robustness.json"));
  ASSERT_TRUE(after.contains("robustness"));
  EXPECT_TRUE(after["cells"] == before["cells"]);
  const json doc = ReadJsonFile(cell / "robustness.json");
  const BenchmarkTask& task = robust.tasks.front();
  const auto policy =
      std::make_shared<const Policy>(PolicyFromJson(json::parse(run_bytes)["policy"]));
  const json direct = DirectStep(client_.get(), task, task.robustness.axes[1], 3, policy);
  EXPECT_TRUE(doc["axes"][1]["steps"][1]["per_episode"] == direct["per_episode"]);

  // a rerun keeps robustness.json; other steps remake it
  const std::string robust_bytes = ReadText(cell / "robustness.json");
  RunBenchmark(client_.get(), robust, selection, options, out.string());
  EXPECT_EQ(ReadText(cell / "robustness.json"), robust_bytes);
  json changed_doc = TinyRobustSuite();
  changed_doc["tasks"][0]["robustness"]["axes"][1]["values"] = {0, 5};
  const json changed = RunBenchmark(client_.get(), ParseSuite(changed_doc, "tiny"), selection,
                                    options, out.string());
  EXPECT_EQ(ReadJsonFile(cell / "robustness.json")["axes"][1]["values"], json({0.0, 5.0}));
  EXPECT_EQ(changed["robustness"]["tasks"]["cartpole-swingup"]["learners"]["bc"]["axes"]["delay"]
                   ["values"],
            json({0.0, 5.0}));
  EXPECT_EQ(ReadText(cell / "run.json"), run_bytes);
  // the summary refuses a robustness file of other axes, naming it
  std::ofstream(cell / "robustness.json") << robust_bytes;
  try {
    BenchmarkSummary(out.string());
    ADD_FAILURE() << "summarised a robustness.json of other axes";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("robustness.json was made with other axes"),
              std::string::npos)
        << e.what();
  }
  // another selection (not only the axes) is still refused
  BenchmarkSelection two = selection;
  two.seeds = 2;
  EXPECT_THROW(RunBenchmark(client_.get(), robust, two, options, out.string()), Error);
}

TEST_F(BenchmarkTest, ALearnerRecipeChangeRunsOnlyThatLearnersCellsAgain) {
  const BenchmarkSelection selection = OneSeed({"bc", "bc-ensemble"});
  const BenchmarkRunOptions options = Silent();
  const fs::path out = dir_ / "run";
  const fs::path bc = out / "runs" / "cartpole-swingup" / "bc" / "b250" / "seed_0";
  const fs::path ensemble = out / "runs" / "cartpole-swingup" / "bc-ensemble" / "b250" / "seed_0";
  RunBenchmark(client_.get(), ParseSuite(TinyRobustSuite(), "tiny"), selection, options,
               out.string());
  const std::string bc_bytes = ReadText(bc / "run.json");
  const auto bc_time = fs::last_write_time(bc / "run.json");
  const std::string bc_robust = ReadText(bc / "robustness.json");
  EXPECT_EQ(ReadJsonFile(ensemble / "run.json")["parameters"]["members"], 3);

  // the ensemble's recipe changes (a task override): its cell runs again,
  // its axes with it; bc's cell and axes are kept
  json doc = TinyRobustSuite();
  doc["tasks"][0]["learners"] = {{"bc-ensemble", {{"members", 2}}}};
  const BenchmarkSuite changed = ParseSuite(doc, "tiny");
  const json summary = RunBenchmark(client_.get(), changed, selection, options, out.string());
  EXPECT_EQ(ReadText(bc / "run.json"), bc_bytes);
  EXPECT_TRUE(fs::last_write_time(bc / "run.json") == bc_time);
  EXPECT_EQ(ReadText(bc / "robustness.json"), bc_robust);
  const json run = ReadJsonFile(ensemble / "run.json");
  EXPECT_EQ(run["parameters"]["members"], 2);
  EXPECT_EQ(run["learner_record"]["members"], 2);
  const BenchmarkTask& task = changed.tasks.front();
  const auto policy = std::make_shared<const Policy>(PolicyFromJson(run["policy"]));
  const json direct = DirectStep(client_.get(), task, task.robustness.axes[0], 0.5, policy);
  EXPECT_TRUE(ReadJsonFile(ensemble / "robustness.json")["axes"][0]["steps"][0]["per_episode"] ==
              direct["per_episode"]);
  EXPECT_EQ(ReadJsonFile(out / "benchmark.json")["suite"], doc);
  ASSERT_EQ(summary["cells"].size(), 2u);

  // a run.json removed by hand runs again with its own axes, not the ones
  // left beside it (here the ensemble's: the same axes, another policy)
  const std::string ensemble_robust = ReadText(ensemble / "robustness.json");
  ASSERT_NE(ensemble_robust, bc_robust);
  fs::remove(bc / "run.json");
  std::ofstream(bc / "robustness.json", std::ios::binary | std::ios::trunc) << ensemble_robust;
  RunBenchmark(client_.get(), changed, selection, options, out.string());
  EXPECT_EQ(ReadText(bc / "run.json"), bc_bytes);  // deterministic
  EXPECT_EQ(ReadText(bc / "robustness.json"), bc_robust);

  // a change of a task (not a learner's recipe) is still another run
  json budgets = doc;
  budgets["tasks"][0]["budgets"] = {300};
  EXPECT_THROW(
      RunBenchmark(client_.get(), ParseSuite(budgets, "tiny"), selection, options, out.string()),
      Error);
}

TEST_F(BenchmarkTest, ASuiteThatAddsATaskRunsOnlyTheNewTasksCells) {
  const BenchmarkSelection selection = OneSeed({"bc"});
  const BenchmarkRunOptions options = Silent();
  const fs::path out = dir_ / "run";
  const fs::path first = out / "runs" / "cartpole-swingup" / "bc" / "b250" / "seed_0";
  RunBenchmark(client_.get(), ParseSuite(TinySuite(), "tiny"), selection, options, out.string());
  const std::string first_bytes = ReadText(first / "run.json");
  const auto first_time = fs::last_write_time(first / "run.json");

  // a second task (the first with other noise) in a new minor version: the
  // first task's cell is kept, the new one's runs, the summary has both
  json doc = TinySuite();
  json added = doc["tasks"][0];
  added["name"] = "cartpole-quiet";
  added["env_options"]["sensor_noise_deg"] = 0.0;
  doc["tasks"].push_back(added);
  doc["version"] = "0.2";
  const json summary =
      RunBenchmark(client_.get(), ParseSuite(doc, "tiny"), selection, options, out.string());
  EXPECT_EQ(ReadText(first / "run.json"), first_bytes);
  EXPECT_TRUE(fs::last_write_time(first / "run.json") == first_time);
  EXPECT_TRUE(fs::exists(out / "runs" / "cartpole-quiet" / "bc" / "b250" / "seed_0" / "run.json"));
  EXPECT_TRUE(fs::exists(out / "reference" / "cartpole-quiet.json"));
  EXPECT_EQ(summary["cells"].size(), 2u);
  EXPECT_EQ(summary["suite_version"], "0.2");
  EXPECT_EQ(ReadJsonFile(out / "benchmark.json")["suite"], doc);

  // adding a task while changing an earlier one is another run
  json changed = doc;
  changed["tasks"].push_back(added);
  changed["tasks"][2]["name"] = "cartpole-third";
  changed["tasks"][0]["budgets"] = {300};
  EXPECT_THROW(
      RunBenchmark(client_.get(), ParseSuite(changed, "tiny"), selection, options, out.string()),
      Error);
}

}  // namespace
}  // namespace demogym
