// `demogym sysid fit|validate` run as real processes on a dataset the test
// writes through learners/dataset.h: an ARX system with known coefficients.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/random.h"
#include "learners/dataset.h"
#include "tests/cli/cli_runner.h"

namespace demogym {
namespace {
namespace fs = std::filesystem;

// Two episodes of y(t+1) = 1.5 y(t) − 0.7 y(t−1) + u(t) + 0.5 u(t−1) with
// a second observation z = 2 y (a column that is not an output here).
std::string WriteArxDataset(const std::string& name) {
  Dataset d;
  d.dataset_id = "demogym/sysid-arx-v0";
  d.env_id = "ArxTest-v0";
  d.observation_space.low = Eigen::Vector2d::Constant(-INFINITY);
  d.observation_space.high = Eigen::Vector2d::Constant(INFINITY);
  d.action_space.low = Eigen::VectorXd::Constant(1, -1);
  d.action_space.high = Eigen::VectorXd::Constant(1, 1);
  d.provenance = {{"observation_names", {"y", "z"}}, {"action_names", {"u"}}};
  Rng rng(5);
  for (int e = 0; e < 2; ++e) {
    const int steps = 400;
    Trajectory t;
    t.seed = e;
    t.initial_state = Eigen::Vector2d::Zero();
    t.actions.resize(steps, 1);
    t.observations.setZero(steps + 1, 2);
    for (int k = 0; k < steps; ++k) t.actions(k, 0) = rng.Uniform(-1, 1);
    for (int k = 1; k < steps; ++k) {
      t.observations(k + 1, 0) = 1.5 * t.observations(k, 0) - 0.7 * t.observations(k - 1, 0) +
                                 t.actions(k, 0) + 0.5 * t.actions(k - 1, 0);
    }
    t.observations.col(1) = 2.0 * t.observations.col(0);
    t.controller_actions.setZero(steps + 1, 1);
    t.rewards.setZero(steps);
    t.terminations.assign(steps, 0);
    t.truncations.assign(steps, 0);
    t.truncations.back() = 1;
    d.episodes.push_back(t);
  }
  const std::string dir = TempPath(name);
  fs::remove_all(dir);
  WriteDataset(dir, d);
  return dir;
}

TEST(CliSysidTest, FitAndValidateAnArxDataset) {
  const std::string dir = WriteArxDataset("sysid_arx");
  const std::string model = TempPath("sysid_lnu.json");
  CliResult r = RunCli("sysid fit " + dir +
                       " --model lnu --na 2 --nb 2 --outputs y --epochs 20 --split 0.75 --out " +
                       model + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json fit = nlohmann::json::parse(r.out);
  EXPECT_EQ(fit["model"], "lnu");
  EXPECT_EQ(fit["inputs"], nlohmann::json({"u"}));  // default: the actions
  EXPECT_EQ(fit["total_samples"], 800);
  EXPECT_EQ(fit["estimation_samples"], 600 - 2 * 2);  // two records, t0 = 2 each
  const nlohmann::json file = nlohmann::json::parse(ReadFile(model));
  EXPECT_EQ(file["format"], "demogym-sysid-model");
  EXPECT_EQ(file["training"]["split"], 0.75);

  r = RunCli("sysid validate " + dir + " --model " + model + " --k 5 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json v = nlohmann::json::parse(r.out);
  EXPECT_EQ(v["k"], 5);
  for (const char* part : {"estimation", "validation"}) {
    for (const char* kind : {"one_step", "k_step", "simulation"}) {
      EXPECT_LT(v[part][kind]["mse"][0].get<double>(), 1e-10) << part << " " << kind;
      EXPECT_GT(v[part][kind]["r2"][0].get<double>(), 1.0 - 1e-10) << part << " " << kind;
    }
  }
  EXPECT_EQ(v["validation"]["samples"], 200 - 2);
  const nlohmann::json& c = v["correlation"]["outputs"][0];
  EXPECT_EQ(c["output"], "y");
  EXPECT_EQ(c["verdicts"].size(), 5u);
  EXPECT_EQ(c["tests"][0]["name"], "ee");
  EXPECT_EQ(c["tests"][0]["lags"].size(), 20u);

  // human text names the parts and the verdicts
  r = RunCli("sysid validate " + dir + " --model " + model);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("validation (198 samples)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("correlation tests: ee"), std::string::npos) << r.out;

  // an MLP NNARX with y and z as outputs, an observation as input
  r = RunCli("sysid fit " + dir +
             " --model nnarx --na 2 --nb 2 --hidden 0 --outputs y --inputs u,z --epochs 5 --out " +
             model);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("inputs u,z, outputs y"), std::string::npos) << r.out;

  // seed 002's [2 2 1] Elman network: two hidden layers
  r = RunCli("sysid fit " + dir + " --model elman --na 2 --nb 2 --hidden 2,2 --outputs y " +
             "--epochs 5 --out " + model + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(ReadFile(model))["hidden"], nlohmann::json({2, 2}));
  fs::remove_all(dir);
  std::remove(model.c_str());
}

TEST(CliSysidTest, BadUsageGivesClearErrors) {
  const std::string dir = WriteArxDataset("sysid_bad");
  const std::string model = TempPath("sysid_bad.json");
  CliResult r = RunCli("sysid");
  EXPECT_EQ(r.exit_code, 2);
  r = RunCli("sysid fit " + dir + " --model narmax --na 2 --nb 2 --out " + model);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown model 'narmax'"), std::string::npos) << r.err;
  r = RunCli("sysid fit " + dir + " --model lnu --na 2 --nb 2 --outputs w --out " + model);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no column 'w'"), std::string::npos) << r.err;
  r = RunCli("sysid fit " + dir + " --model lnu --nb 2 --out " + model);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--na is required"), std::string::npos) << r.err;
  r = RunCli("sysid fit " + dir + " --model lnu --na 500 --nb 2 --outputs y --out " + model);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("lags"), std::string::npos) << r.err;
  r = RunCli("sysid fit " + dir + " --model elman --na 2 --nb 2 --hidden 2,2,2 --out " + model);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("one or two hidden layers"), std::string::npos) << r.err;
  r = RunCli("sysid fit " + dir + " --model lnu --na 2 --nb 2 --split 1.5 --out " + model);
  EXPECT_EQ(r.exit_code, 2);
  r = RunCli("sysid validate " + dir + " --model /nonexistent/m.json --json");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("NOT_FOUND"), std::string::npos) << r.out;
  r = RunCli("sysid fit /nonexistent/dataset --model lnu --na 2 --nb 2 --out " + model);
  EXPECT_EQ(r.exit_code, 1);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace demogym
