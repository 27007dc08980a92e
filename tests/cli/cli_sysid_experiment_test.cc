// `demogym experiment sysid-...` as real processes, in their
// --quick versions (shorter data, fewer epochs): the files they write and
// properties of the identified models that a broken pipeline would miss.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "tests/cli/cli_runner.h"

namespace demogym {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

json RunQuick(const std::string& name, const std::string& out) {
  fs::remove_all(out);
  const CliResult r = RunCli("experiment " + name + " --quick --json --out " + out);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const json line = json::parse(r.out);
  EXPECT_EQ(line["experiment"], name);
  EXPECT_FALSE(line["rows"].empty());
  EXPECT_TRUE(line.contains("seed_result"));
  for (const char* file : {"results.json", "predictions.json", "dataset/data/main_data.hdf5"}) {
    EXPECT_TRUE(fs::exists(fs::path(out) / file)) << file;
  }
  const json results = json::parse(ReadFile(out + "/results.json"));
  EXPECT_EQ(results["kind"], "sysid");
  for (const json& m : results["models"]) {
    EXPECT_TRUE(fs::exists(fs::path(out) / m["file"].get<std::string>())) << m["file"];
  }
  return results;
}

std::map<std::string, json> ByLabel(const json& results) {
  std::map<std::string, json> out;
  for (const json& m : results["models"]) out[m["label"]] = m;
  return out;
}

double ValidationOneStep(const json& m, const char* what, int output = 0) {
  return m["validation"]["one_step"][what][output].get<double>();
}

TEST(CliSysidExperimentTest, ListNamesTheIdentificationExperiments) {
  const CliResult r = RunCli("experiment --list");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"sysid-furuta-nnarmax", "sysid-muscle", "sysid-flexarm"}) {
    EXPECT_NE(r.out.find(name), std::string::npos) << name;
  }
  EXPECT_EQ(RunCli("experiment cartpole-t1-e3 --quick").exit_code, 2);
}

TEST(CliSysidExperimentTest, FurutaNnarmaxPredictsOneStepAndDegradesWithK) {
  const json results = RunQuick("sysid-furuta-nnarmax", TempPath("sysid_furuta"));
  const auto models = ByLabel(results);
  ASSERT_EQ(models.size(), 2u);
  const json& armax = models.at("NNARMAX");
  EXPECT_EQ(armax["orders"], json({{"na", 4}, {"nb", 4}, {"nk", 1}, {"nc", 1}}));
  EXPECT_EQ(armax["hidden"], json({4}));
  EXPECT_EQ(results["data"]["outputs"], json({"alpha", "beta"}));
  // one-step validation error on an episode the model never saw: alpha
  // overall, and its largest error on the MLPrS record (seed 000: < 0.02 rad)
  EXPECT_LT(ValidationOneStep(armax, "rmse", 0), 0.02);
  const json& records = armax["validation"]["one_step_records"];
  ASSERT_EQ(records.size(), 2u);
  EXPECT_LT(records[0]["max_abs"][0].get<double>(), 0.05);
  // the k-step error grows with k (k = 1 and k = 20, both outputs)
  const json& curve = armax["k_curve"];
  ASSERT_EQ(curve["k"].front(), 1);
  for (int i = 0; i < 2; ++i) {
    EXPECT_GT(curve["rmse"].back()[i].get<double>(), 2 * curve["rmse"].front()[i].get<double>());
  }
  EXPECT_EQ(armax["correlation"]["outputs"].size(), 2u);
}

TEST(CliSysidExperimentTest, MuscleUnitsRankAsExpected) {
  const json results = RunQuick("sysid-muscle", TempPath("sysid_muscle"));
  EXPECT_EQ(results["data"]["estimation_samples"], 500);
  EXPECT_EQ(results["data"]["validation_samples"], 500);
  const auto m = ByLabel(results);
  ASSERT_EQ(m.size(), 6u);
  // series-parallel units predict one step ahead well
  for (const char* label : {"LNU", "QNU", "MLP"}) {
    EXPECT_GT(ValidationOneStep(m.at(label), "r2"), 0.9) << label;
  }
  // the MLP beats the linear unit on the test half, static and recurrent
  EXPECT_GT(ValidationOneStep(m.at("MLP"), "r2"), ValidationOneStep(m.at("LNU"), "r2"));
  EXPECT_GT(ValidationOneStep(m.at("DMLP"), "r2"), ValidationOneStep(m.at("DLNU"), "r2"));
}

// seed 002's Table 1 on FlexArm-v0: four SISO outputs, an MLP and an ENN each.
TEST(CliSysidExperimentTest, FlexArmTableShapeAndMlpBeatsElmanOnTheHubs) {
  const json results = RunQuick("sysid-flexarm", TempPath("sysid_flexarm"));
  EXPECT_EQ(results["data"]["estimation_samples"], 675);
  EXPECT_EQ(results["data"]["validation_samples"], 225);
  EXPECT_EQ(results["data"]["minmax"]["u1"], json({-0.7, 0.7}));  // the teacher's levels
  const auto m = ByLabel(results);
  ASSERT_EQ(m.size(), 8u);
  // MLP [2 2 1] delay 8 (hubs), [8 8 1] delay 6 (accelerations); ENN [2 2 1] delay 5 / 8
  const std::map<std::string, std::pair<std::string, int>> mlp = {
      {"theta1", {"u1", 8}}, {"theta2", {"u2", 8}}, {"a1", {"u1", 6}}, {"a2", {"u2", 6}}};
  for (const auto& [out, io] : mlp) {
    SCOPED_TRACE(out);
    const json& n = m.at("MLP " + out);
    const json& e = m.at("ENN " + out);
    EXPECT_EQ(n["inputs"], json({io.first}));
    EXPECT_EQ(n["outputs"], json({out}));
    EXPECT_EQ(n["orders"]["na"], io.second);
    EXPECT_EQ(n["hidden"], io.second == 8 ? json({2, 2}) : json({8, 8}));
    EXPECT_EQ(e["model"], "elman");
    EXPECT_EQ(e["hidden"], json({2, 2}));
    EXPECT_EQ(e["orders"]["nb"], io.second == 8 ? 5 : 8);
    EXPECT_EQ(n["restarts"]["validation_mse"].size(), 2u);
    // the kept start is the best of them
    double least = 1e300;
    for (const json& v : n["restarts"]["validation_mse"]) least = std::min(least, v.get<double>());
    EXPECT_DOUBLE_EQ(ValidationOneStep(n, "mse"), least);
    // one input: five tests over lags 0-20, band 1.96 / sqrt(225 - delay)
    const json& tests = n["correlation"]["outputs"][0]["tests"];
    ASSERT_EQ(tests.size(), 5u);
    EXPECT_NEAR(tests[0]["band"].get<double>(), 1.96 / std::sqrt(225.0 - io.second), 1e-9);
  }
  // the hub angles already show the seed's ranking in the short run
  for (const char* out : {"theta1", "theta2"}) {
    EXPECT_LT(ValidationOneStep(m.at(std::string("MLP ") + out), "mse"),
              ValidationOneStep(m.at(std::string("ENN ") + out), "mse"))
        << out;
  }
  // Table 1 beside ours: 4 rows per model and 4 target rows
  EXPECT_EQ(results["rows"].size(), 8u * 4 + 4);
  EXPECT_EQ(results["rows"][1]["seed"], "0.0000685");
}

}  // namespace
}  // namespace demogym
