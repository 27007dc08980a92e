// Every writing command checks its --out before the work (docs/design.md §9
// "Outputs"): missing folders are created, an unwritable path fails before
// any work, and an existing dataset, policy or results folder is replaced
// only with --force; a collect's journal still resumes.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "learners/dataset.h"
#include "tests/cli/cli_runner.h"

namespace demogym {
namespace {

namespace fs = std::filesystem;

const std::string kCollect =
    "collect CartPoleSwingUp-v0 --teacher bangbang-pd --duration 0.5 --episodes ";

// A fresh temporary folder, removed at the end of the test.
class CliOutputsTest : public testing::Test {
 protected:
  void SetUp() override {
    root_ = TempPath(testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }

  std::string Path(const std::string& name) const { return root_ + "/" + name; }
  // A regular file: a path under it cannot be created, even by root.
  std::string AFile() const {
    const std::string file = Path("a-file");
    std::ofstream(file) << "x";
    return file;
  }

  std::string root_;
};

std::string Bytes(const std::string& path) { return ReadFile(path); }

TEST_F(CliOutputsTest, CollectCreatesMissingParentFolders) {
  const std::string out = Path("a/b/c");
  const CliResult r = RunCli(kCollect + "1 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadDataset(out).episodes.size(), 1u);
}

TEST_F(CliOutputsTest, SecondCollectIntoADatasetIsRefusedUnlessForce) {
  const std::string out = Path("data");
  ASSERT_EQ(RunCli(kCollect + "3 --out " + out).exit_code, 0);
  const std::string hdf5 = Bytes(out + "/data/main_data.hdf5");
  const std::string metadata = Bytes(out + "/data/metadata.json");
  ASSERT_FALSE(hdf5.empty());

  CliResult r = RunCli(kCollect + "1 --out " + out);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(out), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  // the first dataset, byte for byte, and no journal: refused before the work
  EXPECT_EQ(Bytes(out + "/data/main_data.hdf5"), hdf5);
  EXPECT_EQ(Bytes(out + "/data/metadata.json"), metadata);
  EXPECT_FALSE(fs::exists(out + ".journal"));

  r = RunCli(kCollect + "1 --force --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadDataset(out).episodes.size(), 1u);

  // an empty folder is no dataset: written without --force
  const std::string empty = Path("empty");
  fs::create_directories(empty);
  EXPECT_EQ(RunCli(kCollect + "1 --out " + empty).exit_code, 0);
}

TEST_F(CliOutputsTest, AnInterruptedCollectStillResumesFromItsJournal) {
  const std::string out = Path("resumed");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    freopen("/dev/null", "w", stderr);  // its progress lines
    const std::string flag = "--out=" + out;
    execl(DEMOGYM_CLI_PATH, DEMOGYM_CLI_PATH, "collect", "CartPoleSwingUp-v0", "--teacher",
          "bangbang-pd", "--episodes", "40", "--episodes-per-request", "1", "--duration", "5",
          flag.c_str(), (char*)nullptr);
    _exit(127);
  }
  // wait for a few journalled episodes, then kill
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  int journalled = 0;
  while (std::chrono::steady_clock::now() < deadline && journalled < 2) {
    journalled = 0;
    std::error_code error;
    for (const auto& entry : fs::directory_iterator(out + ".journal", error)) {
      journalled += entry.path().filename().string().rfind("episode-", 0) == 0;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the job finished before it was killed";
  ASSERT_GE(journalled, 2);

  const CliResult r = RunCli(
      "collect CartPoleSwingUp-v0 --teacher bangbang-pd --episodes 40 --episodes-per-request 1 "
      "--duration 5 --out " +
      out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("resuming after"), std::string::npos) << r.err;
  EXPECT_EQ(ReadDataset(out).episodes.size(), 40u);
  EXPECT_FALSE(fs::exists(out + ".journal"));
}

TEST_F(CliOutputsTest, TrainRefusesAnExistingPolicyUnlessForce) {
  const std::string data = Path("d");
  ASSERT_EQ(RunCli(kCollect + "1 --out " + data).exit_code, 0);
  const std::string policy = Path("p/q/policy.json");  // folders created
  const std::string train = "train " + data + " --hidden 2 --epochs 3 --quiet --out " + policy;
  ASSERT_EQ(RunCli(train).exit_code, 0);
  const std::string before = Bytes(policy);
  ASSERT_FALSE(before.empty());

  CliResult r = RunCli(train + " --seed 7");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(policy), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  EXPECT_EQ(Bytes(policy), before);

  r = RunCli(train + " --seed 7 --force");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(Bytes(policy), before);  // other initial weights
}

TEST_F(CliOutputsTest, TrainWithAnUnwritableOutFailsBeforeTraining) {
  const std::string data = Path("d");
  ASSERT_EQ(RunCli(kCollect + "1 --out " + data).exit_code, 0);
  const std::string out = AFile() + "/sub/policy.json";
  const auto start = std::chrono::steady_clock::now();
  const CliResult r = RunCli("train " + data + " --hidden 5 --epochs 100000 --out " + out);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(out), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("train: restart"), std::string::npos) << "it trained first:\n" << r.err;
  EXPECT_LT(seconds, 5.0);
}

TEST_F(CliOutputsTest, EvaluateOutCreatesFoldersAndIsCheckedFirst) {
  const std::string base =
      "evaluate CartPoleSwingUp-v0 --teacher bangbang-pd --protocol random:2,7 ";
  const std::string out = Path("x/y/outcomes.json");
  CliResult r = RunCli(base + "--out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(ReadFile(out))["episodes"], 2);

  r = RunCli(base + "--out " + AFile() + "/outcomes.json");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(r.out.find("successes"), std::string::npos) << "it evaluated first:\n" << r.out;
}

TEST_F(CliOutputsTest, ExperimentAndDaggerRefuseAFolderOfOtherFiles) {
  const std::string out = Path("busy");
  fs::create_directories(out);
  std::ofstream(out + "/notes.txt") << "mine";
  CliResult r = RunCli("experiment cartpole-t1-e3 --epochs 3 --out " + out);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  r = RunCli(
      "dagger CartPoleSwingUp-v0 --teacher bangbang-pd --init-episodes 1 --init-duration 1 "
      "--rounds 1 --out " +
      out);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  EXPECT_EQ(ReadFile(out + "/notes.txt"), "mine");
  EXPECT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator()), 1);
}

TEST_F(CliOutputsTest, DaggerResumesItsOwnRunWithoutForce) {
  const std::string out = Path("dagger");
  const std::string run =
      "dagger CartPoleSwingUp-v0 --teacher bangbang-pd --init-episodes 1 --init-duration 1 "
      "--episodes-per-round 1 --duration 1 --inputs theta,theta_dot --epochs 3 --restarts 1 "
      "--validation-episodes 1 --no-grid36 --rounds 1 --out " +
      out;
  ASSERT_EQ(RunCli(run).exit_code, 0);
  const std::string policy = Bytes(out + "/policy.json");
  CliResult r = RunCli(run);  // the same job: its rounds kept
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("round 1 complete"), std::string::npos) << r.err;
  EXPECT_EQ(Bytes(out + "/policy.json"), policy);
  // another job in the same folder: refused
  r = RunCli(run + " --seed 5");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
}

TEST_F(CliOutputsTest, MergeAndKeygenCreateFoldersAndMergeKeepsADataset) {
  const std::string shard = Path("shard");
  ASSERT_EQ(RunCli(kCollect + "2 --shard 0/1 --out " + shard).exit_code, 0);
  const std::string merged = Path("m/n/merged");
  ASSERT_EQ(RunCli("merge --out " + merged + " " + shard).exit_code, 0);
  const std::string before = Bytes(merged + "/data/main_data.hdf5");
  const CliResult again = RunCli("merge --out " + merged + " " + shard);
  EXPECT_EQ(again.exit_code, 2) << again.err;
  EXPECT_NE(again.err.find("--force"), std::string::npos) << again.err;
  EXPECT_EQ(Bytes(merged + "/data/main_data.hdf5"), before);
  EXPECT_EQ(RunCli("merge --force --out " + merged + " " + shard).exit_code, 0);

  const std::string prefix = Path("keys/deep/client");
  ASSERT_EQ(RunCli("keygen --out " + prefix).exit_code, 0);
  EXPECT_TRUE(fs::exists(prefix + ".key"));
  EXPECT_TRUE(fs::exists(prefix + ".key.pub"));
}

}  // namespace
}  // namespace demogym
