// Errors that name the problem, with the real `demogym` process: a damaged
// dataset given to train (no HDF5 error stack, the file named, exit 1), and
// a collect the server refuses, which leaves no journal behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/cli/cli_runner.h"

namespace demogym {
namespace {
namespace fs = std::filesystem;

TEST(CliErrorsTest, TrainOnATruncatedDatasetNamesTheFileWithoutHdf5Noise) {
  const std::string dir = TempPath("truncated");
  fs::remove_all(dir);
  ASSERT_EQ(RunCli("collect CartPoleSwingUp-v0 --teacher bangbang-pd --episodes 2 --duration 1 "
                   "--out " +
                   dir)
                .exit_code,
            0);
  const std::string train = "train " + dir + " --hidden 2 --epochs 2 --restarts 1 --out ";
  const CliResult intact = RunCli(train + TempPath("intact.json"));
  ASSERT_EQ(intact.exit_code, 0) << "the intact dataset trains: " << intact.err;
  // cut the file in half
  const fs::path file = fs::path(dir) / "data" / "main_data.hdf5";
  fs::resize_file(file, fs::file_size(file) / 2);
  const CliResult r = RunCli(train + TempPath("truncated.json"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(r.err.find("HDF5-DIAG"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("INVALID_ARGUMENT: " + file.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("collect it again"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("#000"), std::string::npos) << "no HDF5 error stack: " << r.err;
  EXPECT_FALSE(fs::exists(TempPath("truncated.json")));
  fs::remove_all(dir);
  fs::remove(TempPath("intact.json"));
}

// A collect the server refuses leaves no DIR.journal/, and the next valid
// collect to DIR says nothing about another job's journal.
TEST(CliErrorsTest, RefusedCollectLeavesNoJournal) {
  const std::string dir = TempPath("refused");
  const std::string journal = dir + ".journal";
  fs::remove_all(dir);
  fs::remove_all(journal);
  const std::string base =
      "collect CartPoleSwingUp-v0 --episodes 2 --duration 1 --out " + dir + " ";
  // a teacher of another env; a negative sensor noise
  for (const std::string& bad : {std::string("--teacher energy-lqr"),
                                 std::string("--teacher bangbang-pd --sensor-noise-deg -3")}) {
    const CliResult r = RunCli(base + bad);
    EXPECT_NE(r.exit_code, 0) << bad;
    EXPECT_NE(r.err.find("INVALID_ARGUMENT"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(journal)) << bad << " left " << journal;
    EXPECT_FALSE(fs::exists(dir)) << bad;
  }
  const CliResult ok = RunCli(base + "--teacher bangbang-pd");
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_EQ(ok.err.find("another job"), std::string::npos) << ok.err;
  EXPECT_NE(ok.err.find("demonstrate: 2/2 episodes"), std::string::npos) << ok.err;
  EXPECT_FALSE(fs::exists(journal)) << "removed once the dataset is written";

  // a refused job leaves another job's journal as it was, too
  fs::remove_all(dir);
  fs::create_directory(journal);
  std::ofstream(fs::path(journal) / "job.pb") << "another job";
  const CliResult refused = RunCli(base + "--teacher energy-lqr");
  EXPECT_NE(refused.exit_code, 0);
  std::ifstream job(fs::path(journal) / "job.pb");
  std::string kept;
  std::getline(job, kept);
  EXPECT_EQ(kept, "another job");
  fs::remove_all(dir);
  fs::remove_all(journal);
}

// --endpoint is checked before any try: a host that does not resolve (the
// .invalid domain never does) and a missing transport are named at once.
TEST(CliErrorsTest, EndpointThatDoesNotResolveOrHasNoTransport) {
  CliResult r = RunCli("envs --endpoint tcp://no-such-host.invalid:5555 --timeout 5");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("INVALID_ARGUMENT: endpoint 'tcp://no-such-host.invalid:5555': the host "
                       "'no-such-host.invalid' does not resolve"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("running"), std::string::npos) << r.err;
  r = RunCli("envs --endpoint 127.0.0.1:5602");  // bad usage
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--endpoint '127.0.0.1:5602' has no transport: use tcp://127.0.0.1:5602"),
            std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace demogym
