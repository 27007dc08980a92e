// `demogym dagger` as a real process: every bad input is a usage error that
// names its option, and a short run prints rounds.json's document and writes
// the rounds' files.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/cli/cli_runner.h"

namespace demogym {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// A short run on the cart-pole without --teacher and --rounds.
constexpr char kBase[] =
    "dagger CartPoleSwingUp-v0 --init-episodes 1 --init-duration 0.5 --episodes-per-round 1 "
    "--duration 2 --inputs theta,theta_dot --epochs 5 --restarts 1 --validation-episodes 2 "
    "--no-grid36";
const std::string kShort = std::string(kBase) + " --teacher bangbang-pd --rounds 1";

TEST(CliDaggerTest, BadInputNamesTheOption) {
  const std::string out = TempPath("dagger_bad");
  const std::string other = TempPath("dagger_other_env");
  fs::remove_all(other);
  ASSERT_EQ(RunCli("collect CartPoleSwingUp-v0 --teacher bangbang-pd --episodes 1 --duration "
                   "0.2 --out " +
                   other)
                .exit_code,
            0);
  const std::pair<std::string, std::string> cases[] = {
      {kShort + " --beta 1.5", "--beta"},
      {kShort + " --beta -0.5", "--beta"},
      {kShort + " --beta linear:x", "--beta"},
      {kShort + " --beta cosine", "--beta"},
      {std::string(kBase) + " --teacher bangbang-pd --rounds 0", "--rounds"},
      {std::string(kBase) + " --teacher no-such-teacher", "--teacher"},
      {"dagger FurutaSwingUp-v0 --teacher furuta-energy-lqr --init-data " + other, "--init-data"},
      {kShort + " --target applied", "--target"},
  };
  for (const auto& [args, option] : cases) {
    const CliResult r = RunCli(args + " --out " + out);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(option + ": "), std::string::npos) << args << "\n" << r.err;
  }
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(other);
}

TEST(CliDaggerTest, ShortRunPrintsTheRoundsAndWritesTheirFiles) {
  const std::string out = TempPath("dagger_short");
  fs::remove_all(out);
  const CliResult r = RunCli(kShort + " --beta exp:0.5 --json --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json doc = json::parse(r.out);
  EXPECT_EQ(doc["kind"], "dagger");
  EXPECT_EQ(doc["beta_schedule"], "exp:0.5");
  EXPECT_EQ(doc["out"], out);
  ASSERT_EQ(doc["rounds"].size(), 2u);
  EXPECT_DOUBLE_EQ(doc["rounds"][1]["beta"].get<double>(), 0.5);
  EXPECT_NE(r.err.find("dagger: round 1"), std::string::npos) << r.err;
  for (const char* file : {"rounds.json", "policy.json", "round_0/policy.json",
                           "round_1/policy.json", "round_1/dataset/data/metadata.json"}) {
    EXPECT_TRUE(fs::exists(fs::path(out) / file)) << file;
  }
  fs::remove_all(out);
}

}  // namespace
}  // namespace demogym
