// `demogym benchmark archive`, `unpack` and `compare` as real processes on a
// one-cell suite file: the archive's bytes are the same twice, its unpacked
// run has the run's summary.json bytes, a run compared with its own archive
// ties (probability of improvement 0.50), and bad input is a clear error.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/cli/cli_runner.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;

constexpr char kTinySuite[] = R"({
 "format": "demogym-benchmark-suite", "name": "tiny-cli", "version": "0.1",
 "seeds": 2, "bootstrap": {"reps": 100, "profile_reps": 20, "seed": 1},
 "learners": [{"name": "bc", "kind": "bc"}],
 "tasks": [{"name": "cartpole-swingup", "env_id": "CartPoleSwingUp-v0", "teacher": "bangbang-pd",
   "env_options": {"sensor_noise_deg": 1.0, "actuator_noise_power": 0.1},
   "init": "fixed", "episode_duration_s": 2,
   "train": {"inputs": ["theta", "theta_dot"], "hidden": [3], "epochs": 3, "restarts": 1},
   "budgets": [150], "protocols": ["grid36"]}]})";

TEST(CliBenchmarkCompareTest, ArchiveUnpackAndCompare) {
  const fs::path dir = TempPath("benchmark-compare");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string suite = (dir / "tiny.json").string();
  std::ofstream(suite) << kTinySuite;
  const std::string run = (dir / "run").string();
  const CliResult r = RunCli("benchmark run --suite-file " + suite + " --out " + run);
  ASSERT_EQ(r.exit_code, 0) << r.err;

  const std::string archive = (dir / "a.json").string();
  const CliResult a = RunCli("benchmark archive " + run + " --out " + archive);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_NE(a.out.find("archived 2 cells"), std::string::npos) << a.out;
  const std::string bytes = ReadFile(archive);
  ASSERT_EQ(RunCli("benchmark archive " + run + " --out " + archive).exit_code, 0);
  EXPECT_TRUE(ReadFile(archive) == bytes);

  const std::string unpacked = (dir / "unpacked").string();
  const CliResult u = RunCli("benchmark unpack " + archive + " --out " + unpacked);
  ASSERT_EQ(u.exit_code, 0) << u.err;
  EXPECT_TRUE(ReadFile(unpacked + "/summary.json") == ReadFile(run + "/summary.json"));

  const std::string compared = (dir / "compared").string();
  const CliResult c =
      RunCli("benchmark compare " + run + " --baseline " + archive + " --out " + compared);
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_NE(c.out.find("| bc-user | bc | 0 | 0.50 ["), std::string::npos) << c.out;
  EXPECT_TRUE(fs::exists(compared + "/summary.json"));

  const CliResult none = RunCli("benchmark compare " + (dir / "none").string() + " --baseline " +
                                archive + " --out " + compared);
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_NE(none.err.find("is not a benchmark run"), std::string::npos) << none.err;
  const CliResult unknown = RunCli("benchmark compare " + run);  // no shipped tiny-cli
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("no shipped baseline 'tiny-cli'"), std::string::npos) << unknown.err;

  // another selection into the same folder: refused, then replaced with --force
  const CliResult other = RunCli("benchmark run --suite-file " + suite + " --seeds 1 --out " + run);
  EXPECT_EQ(other.exit_code, 1);
  EXPECT_NE(other.err.find("--force"), std::string::npos) << other.err;
  const CliResult forced =
      RunCli("benchmark run --suite-file " + suite + " --seeds 1 --force --out " + run);
  ASSERT_EQ(forced.exit_code, 0) << forced.err;
  EXPECT_FALSE(fs::exists(run + "/runs/cartpole-swingup/bc/b150/seed_1000"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace demogym
