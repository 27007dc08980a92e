// `demogym experiment NAME --seeds K` as a real process: usage errors name
// --seeds, identification experiments are refused, and a short sweep writes
// one directory per seed and summary.json, its first seed the plain run's
// (the same policy but for its training time, the same successes).
// `demogym evaluate --json` carries the Wilson interval of its successes.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "core/statistics.h"
#include "experiments/seed_sweep.h"
#include "tests/cli/cli_runner.h"

namespace demogym {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

TEST(CliSeedsTest, BadSeedCountsAreUsageErrorsNamingSeeds) {
  for (const char* value : {"0", "two", "-3", "101"}) {
    const CliResult r = RunCli(std::string("experiment cartpole-t1-e3 --seeds ") + value +
                               " --out " + TempPath("bad_seeds"));
    EXPECT_EQ(r.exit_code, 2) << value;
    EXPECT_NE(r.err.find("--seeds"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(TempPath("bad_seeds")));
}

TEST(CliSeedsTest, IdentificationExperimentsAreRefused) {
  const CliResult r = RunCli("experiment sysid-muscle --seeds 2 --out " + TempPath("sysid"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("sysid-muscle is an identification experiment"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(TempPath("sysid")));
}

TEST(CliSeedsTest, ShortSweepWritesEachSeedAndTheSummaryItsFirstSeedThePlainRun) {
  const std::string out = TempPath("sweep"), plain = TempPath("plain");
  fs::remove_all(out);
  fs::remove_all(plain);
  const CliResult r = RunCli("experiment cartpole-t1-e3 --epochs 5 --seeds 2 --json --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json sweep = json::parse(r.out);
  EXPECT_EQ(json::parse(ReadFile(out + "/summary.json")), sweep);
  EXPECT_EQ(sweep["experiment"], "cartpole-t1-e3");
  EXPECT_EQ(sweep["seed_result"], "36/36");
  EXPECT_EQ(sweep["seeds"], json({0, kSeedStride}));
  ASSERT_EQ(sweep["runs"].size(), 2u);
  for (const json& run : sweep["runs"]) {
    const std::string dir = out + "/seed_" + std::to_string(run["seed"].get<uint64_t>());
    EXPECT_EQ(run["out"], dir);
    const json results = json::parse(ReadFile(dir + "/results.json"));
    EXPECT_EQ(results["row"], run["row"]);
    EXPECT_TRUE(fs::exists(dir + "/policy.json"));
  }

  // each protocol's summary pools the rows' fractions
  for (const char* protocol : {"grid36", "random:100,7"}) {
    const json& s = sweep["summary"][protocol];
    int pooled = 0, episodes = 0;
    for (size_t i = 0; i < 2; ++i) {
      const SuccessFraction f =
          ParseSuccessFraction(sweep["runs"][i]["row"][protocol].get<std::string>());
      EXPECT_EQ(s["successes"][i], f.successes) << protocol;
      pooled += f.successes;
      episodes += f.episodes;
    }
    EXPECT_EQ(s["pooled"], std::to_string(pooled) + "/" + std::to_string(episodes));
    const Interval w = WilsonInterval(pooled, episodes);
    EXPECT_DOUBLE_EQ(s["wilson95"][0].get<double>(), w.low);
    EXPECT_DOUBLE_EQ(s["wilson95"][1].get<double>(), w.high);
  }

  // --seed-index 1 runs seed 1000 alone, as the sweep does; merge --experiments
  // summarises it with the sweep's seed 0 into the sweep's summary
  const std::string part = TempPath("part");
  fs::remove_all(part);
  const CliResult one = RunCli(
      "experiment cartpole-t1-e3 --epochs 5 --seeds 2 --seed-index 1 --out " + part + " --json");
  ASSERT_EQ(one.exit_code, 0) << one.err;
  // a row without its wall times
  const auto timeless = [](json row) {
    row.erase("train_seconds");
    row.erase("train_seconds_per_restart");
    return row;
  };
  EXPECT_EQ(timeless(json::parse(one.out)["row"]), timeless(sweep["runs"][1]["row"]));
  const CliResult merged = RunCli("merge --experiments --json --out " + part + " " + out +
                                  "/seed_0 " + part + "/seed_1000");
  ASSERT_EQ(merged.exit_code, 0) << merged.err;
  const json parts = json::parse(merged.out);
  EXPECT_EQ(json::parse(ReadFile(part + "/summary.json")), parts);
  for (const char* key : {"experiment", "kind", "seeds", "protocols", "summary"}) {
    EXPECT_EQ(parts[key], sweep[key]) << key;
  }
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(timeless(parts["runs"][i]["row"]), timeless(sweep["runs"][i]["row"]));
  }
  const CliResult missing = RunCli("merge --experiments --out " + part + " " + part + "/seed_1000");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("seed index 0 of 2 is missing"), std::string::npos) << missing.err;
  fs::remove_all(part);

  // seed 0 is the plain run: the same policy, so the same successes
  const CliResult p = RunCli("experiment cartpole-t1-e3 --epochs 5 --json --out " + plain);
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const json plain_row = json::parse(p.out)["row"];
  const json& seed0 = sweep["runs"][0]["row"];
  json seed0_policy = json::parse(ReadFile(out + "/seed_0/policy.json"));
  json plain_policy = json::parse(ReadFile(plain + "/policy.json"));
  for (json* policy : {&seed0_policy, &plain_policy}) (*policy)["training"].erase("train_seconds");
  EXPECT_EQ(seed0_policy.dump(), plain_policy.dump());  // the weights to the last bit
  for (const char* key : {"grid36", "random:100,7", "final_mse", "epochs", "samples"}) {
    EXPECT_EQ(seed0[key], plain_row[key]) << key;
  }
  fs::remove_all(out);
  fs::remove_all(plain);
}

TEST(CliSeedsTest, EvaluateCarriesTheWilsonIntervalOfItsSuccesses) {
  const CliResult r =
      RunCli("evaluate CartPoleSwingUp-v0 --teacher bangbang-pd --protocol random:8,7 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  const Interval w = WilsonInterval(j["successes"].get<int>(), j["episodes"].get<int>());
  ASSERT_EQ(j["wilson95"].size(), 2u);
  EXPECT_DOUBLE_EQ(j["wilson95"][0].get<double>(), w.low);
  EXPECT_DOUBLE_EQ(j["wilson95"][1].get<double>(), w.high);
  const CliResult text =
      RunCli("evaluate CartPoleSwingUp-v0 --teacher bangbang-pd --protocol random:8,7");
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find(", Wilson 95 % ["), std::string::npos) << text.out;
}

}  // namespace
}  // namespace demogym
