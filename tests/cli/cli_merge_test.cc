// `demogym collect --shard I/N` and `demogym merge` as real processes
// (docs/design.md §6.5): the merge of 1, 2, 3 and 4 shards equals the
// unsharded collect byte for byte (data/main_data.hdf5; metadata.json but
// for "combined_datasets"), evaluate shards (random:N and grid36) merge into
// the whole evaluation, and mismatched, missing or overlapping shards are
// refused naming the field or the index.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "learners/dataset.h"
#include "tests/cli/cli_runner.h"
#include "tests/clients/loopback_server.h"

namespace demogym {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// 7 short random-start cart-pole episodes with sensor noise and a disturbance
std::string Job(const std::string& noise_deg = "1", const std::string& seed = "11") {
  return "collect CartPoleSwingUp-v0 --teacher bangbang-pd --episodes 7 --duration 1 --init "
         "random --actuator-noise-power 0.1 --sensor-noise-deg " +
         noise_deg + " --seed " + seed;
}

class CliMergeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = StartLoopbackServer();
    root_ = TempPath("merge");
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }

  // `demogym ARGS --endpoint` of the test's server
  CliResult Run(const std::string& args) {
    return RunCli(args + " --endpoint " + server_->endpoint());
  }
  // collect shard I/N (or the whole job for n = 0) into root_/NAME
  std::string Collect(const std::string& name, int i, int n, const std::string& job = Job()) {
    const std::string dir = root_ + "/" + name;
    const std::string shard =
        n > 0 ? " --shard " + std::to_string(i) + "/" + std::to_string(n) : std::string();
    const CliResult r = Run(job + shard + " --out " + dir);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return dir;
  }
  CliResult Merge(const std::string& out, const std::vector<std::string>& shards) {
    std::string args = "merge --out " + out;
    for (const std::string& s : shards) args += " " + s;
    return RunCli(args);
  }

  std::unique_ptr<Server> server_;
  std::string root_;
};

TEST_F(CliMergeTest, MergedShardsEqualTheUnshardedCollectByteForByte) {
  const std::string whole = Collect("whole", 0, 0);
  const std::string hdf5 = ReadFile(whole + "/data/main_data.hdf5");
  const json meta = json::parse(ReadFile(whole + "/data/metadata.json"));
  ASSERT_FALSE(hdf5.empty());
  for (int n = 1; n <= 4; ++n) {
    std::vector<std::string> shards;
    int episodes = 0;
    for (int i = n - 1; i >= 0; --i) {  // any order
      shards.push_back(Collect("s" + std::to_string(n) + "_" + std::to_string(i), i, n));
      const json m = json::parse(ReadFile(shards.back() + "/data/metadata.json"));
      EXPECT_EQ(m["demogym"]["shard"]["index"], i);
      EXPECT_EQ(m["demogym"]["shard"]["count"], n);
      EXPECT_EQ(m["demogym"]["shard"]["first_episode"], i * 7 / n);
      EXPECT_EQ(m["demogym"]["episodes"], 7);
      episodes += m["total_episodes"].get<int>();
    }
    EXPECT_EQ(episodes, 7);
    const std::string merged = root_ + "/merged" + std::to_string(n);
    const CliResult r = Merge(merged, shards);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(ReadFile(merged + "/data/main_data.hdf5") == hdf5) << n << " shards";
    json merged_meta = json::parse(ReadFile(merged + "/data/metadata.json"));
    ASSERT_EQ(merged_meta["combined_datasets"].size(), static_cast<size_t>(n));
    EXPECT_EQ(merged_meta["combined_datasets"][0], shards.back());  // shard 0 first
    merged_meta.erase("combined_datasets");
    EXPECT_EQ(merged_meta, meta) << n << " shards";
  }
}

TEST_F(CliMergeTest, MismatchedMissingAndOverlappingShardsAreRefused) {
  const std::string a = Collect("a", 0, 2), b = Collect("b", 1, 2);
  const std::string noisy = Collect("noisy", 1, 2, Job("2"));
  const std::string seeded = Collect("seeded", 1, 2, Job("1", "12"));
  const std::string teacher = root_ + "/teacher";  // another env and teacher
  ASSERT_EQ(Run("collect CartPoleSwingUpHome-v0 --teacher energy-lqr --episodes 7 --duration 1 "
                "--init random --sensor-noise-deg 1 --actuator-noise-power 0.1 --seed 11 "
                "--shard 1/2 --out " +
                teacher)
                .exit_code,
            0);
  const struct {
    std::vector<std::string> shards;
    std::string message;
  } cases[] = {
      {{a, noisy}, "demogym.env_options"}, {{a, seeded}, "demogym.seed"},
      {{a, teacher}, "algorithm_name"},    {{a}, "shard 1/2 is missing"},
      {{b}, "shard 0/2 is missing"},       {{a, b, b}, "overlapping shards"},
  };
  for (const auto& c : cases) {
    const std::string out = root_ + "/refused";
    const CliResult r = Merge(out, c.shards);
    EXPECT_EQ(r.exit_code, 1) << c.message;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.message;
  }
  // --shard itself: a usage error naming it
  const CliResult bad = Run(Job() + " --shard 2/2 --out " + root_ + "/bad");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("shard 2/2"), std::string::npos) << bad.err;
  const CliResult many = Run(Job() + " --shard 0/8 --out " + root_ + "/bad");
  EXPECT_EQ(many.exit_code, 2);
  EXPECT_NE(many.err.find("8 shards"), std::string::npos) << many.err;
}

TEST_F(CliMergeTest, EvaluateShardsSummedEqualTheWholeEvaluation) {
  const std::string job =
      "evaluate CartPoleSwingUp-v0 --teacher bangbang-pd --protocol random:7,7 --duration 1 "
      "--sensor-noise-deg 1";
  const CliResult whole = Run(job + " --json");
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  std::vector<std::string> parts;
  for (int i = 0; i < 3; ++i) {
    parts.push_back(root_ + "/part" + std::to_string(i) + ".json");
    const CliResult r = Run(job + " --shard " + std::to_string(i) + "/3 --out " + parts.back());
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const json part1 = json::parse(ReadFile(parts[1]));
  EXPECT_EQ(part1["shard"]["first_episode"], 2);
  EXPECT_EQ(part1["per_episode"][0]["index"], 2);
  const std::string out = root_ + "/evaluation.json";
  const CliResult merged = RunCli("merge --evaluations --json --out " + out + " " + parts[2] + " " +
                                  parts[0] + " " + parts[1]);
  ASSERT_EQ(merged.exit_code, 0) << merged.err;
  EXPECT_EQ(json::parse(merged.out), json::parse(whole.out));
  EXPECT_EQ(json::parse(ReadFile(out)), json::parse(whole.out));
  const CliResult missing =
      RunCli("merge --evaluations --out " + out + " " + parts[0] + " " + parts[2]);
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("shard 1/3 is missing"), std::string::npos) << missing.err;
}

TEST_F(CliMergeTest, Grid36ShardsSummedEqualTheWholeEvaluation) {
  // grid36's 36 starts in 3 blocks of 12
  const std::string job =
      "evaluate CartPoleSwingUp-v0 --teacher bangbang-pd --duration 0.3 --sensor-noise-deg 1";
  const CliResult whole = Run(job + " --json");
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  std::vector<std::string> parts;
  for (int i = 0; i < 3; ++i) {
    parts.push_back(root_ + "/grid" + std::to_string(i) + ".json");
    const std::string shard = " --shard " + std::to_string(i) + "/3 --out " + parts.back();
    // shard 0 on an embedded server of 1 thread, the others on the fixture's
    const CliResult r = i == 0 ? RunCli(job + " --threads 1" + shard) : Run(job + shard);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const json part2 = json::parse(ReadFile(parts[2]));
  EXPECT_EQ(part2["shard"]["first_episode"], 24);
  EXPECT_EQ(part2["per_episode"][0]["index"], 24);
  EXPECT_EQ(part2["protocol"], "grid36");
  const std::string out = root_ + "/grid.json";
  const CliResult merged = RunCli("merge --evaluations --json --out " + out + " " + parts[1] + " " +
                                  parts[0] + " " + parts[2]);
  ASSERT_EQ(merged.exit_code, 0) << merged.err;
  EXPECT_EQ(json::parse(merged.out), json::parse(whole.out));
  const CliResult many = Run(job + " --shard 0/37 --out " + root_ + "/bad.json");
  EXPECT_EQ(many.exit_code, 2);
  EXPECT_NE(many.err.find("36 episodes"), std::string::npos) << many.err;
}

}  // namespace
}  // namespace demogym
