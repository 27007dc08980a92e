#include "learners/dataset.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "core/random.h"
#include "core/status.h"

namespace demogym {
namespace {
namespace fs = std::filesystem;

Dataset MakeDataset(int episodes, int steps, uint64_t seed) {
  Dataset d;
  d.dataset_id = "demogym/test-v0";
  d.env_id = "CartPoleSwingUp-v0";
  d.observation_space.low = Eigen::Vector4d(-INFINITY, -INFINITY, 0, -INFINITY);
  d.observation_space.high = Eigen::Vector4d(INFINITY, INFINITY, 2 * M_PI, INFINITY);
  d.action_space.low = Eigen::VectorXd::Constant(1, -20);
  d.action_space.high = Eigen::VectorXd::Constant(1, 20);
  d.provenance = {{"teacher", "bangbang-pd"}, {"sensor_noise_deg", 1.0}};
  Rng rng(seed);
  for (int e = 0; e < episodes; ++e) {
    Trajectory t;
    t.seed = seed + e;
    t.initial_state = Eigen::Vector4d(0, 0, M_PI, 0);
    t.observations = Eigen::MatrixXd::NullaryExpr(steps + 1, 4, [&] { return rng.Normal(); });
    t.actions = Eigen::MatrixXd::NullaryExpr(steps, 1, [&] { return rng.Normal(); });
    t.controller_actions = Eigen::MatrixXd::NullaryExpr(steps + 1, 1, [&] { return rng.Normal(); });
    t.rewards = Eigen::VectorXd::NullaryExpr(steps, [&] { return rng.Normal(); });
    t.terminations.assign(steps, 0);
    t.truncations.assign(steps, 0);
    t.truncations.back() = 1;
    t.success = e % 2 == 0;
    d.episodes.push_back(t);
  }
  return d;
}

fs::path TempDir(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("demogym_dataset_test_" + std::to_string(getpid()));
  fs::create_directories(p);
  return p / name;
}

void ExpectEqual(const Dataset& a, const Dataset& b) {
  ASSERT_EQ(a.episodes.size(), b.episodes.size());
  EXPECT_EQ(a.dataset_id, b.dataset_id);
  EXPECT_EQ(a.env_id, b.env_id);
  for (size_t i = 0; i < a.episodes.size(); ++i) {
    const Trajectory &x = a.episodes[i], &y = b.episodes[i];
    EXPECT_EQ(x.observations, y.observations);
    EXPECT_EQ(x.actions, y.actions);
    EXPECT_EQ(x.controller_actions, y.controller_actions);
    EXPECT_EQ(x.rewards, y.rewards);
    EXPECT_EQ(x.terminations, y.terminations);
    EXPECT_EQ(x.truncations, y.truncations);
    EXPECT_EQ(x.seed, y.seed);
    EXPECT_EQ(x.initial_state, y.initial_state);
  }
}

TEST(DatasetTest, RoundTripAndMetadata) {
  const fs::path dir = TempDir("roundtrip");
  const Dataset d = MakeDataset(3, 50, 11);
  WriteDataset(dir.string(), d);
  EXPECT_TRUE(fs::exists(dir / "data" / "main_data.hdf5"));
  const Dataset back = ReadDataset(dir.string());
  ExpectEqual(d, back);
  EXPECT_EQ(back.observation_space.high[2], 2 * M_PI);
  EXPECT_TRUE(std::isinf(back.observation_space.low[0]));
  std::ifstream in(dir / "data" / "metadata.json");
  const nlohmann::json meta = nlohmann::json::parse(in);
  EXPECT_EQ(meta["total_episodes"], 3);
  EXPECT_EQ(meta["total_steps"], 150);
  EXPECT_EQ(meta["data_format"], "hdf5");
  EXPECT_TRUE(meta["observation_space"].is_string());
  EXPECT_EQ(meta["demogym"]["teacher"], "bangbang-pd");
  fs::remove_all(dir.parent_path());
}

TEST(DatasetTest, BadDirectoriesGiveClearErrors) {
  try {
    WriteDataset("/nonexistent-parent-dir/ds", MakeDataset(1, 5, 1));
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos);
  }
  if (geteuid() != 0) {  // root writes anywhere
    EXPECT_THROW(WriteDataset("/proc/ds", MakeDataset(1, 5, 1)), Error);
  }
  EXPECT_THROW(WriteDataset("/proc/ds", MakeDataset(1, 5, 1)), Error);
  try {
    ReadDataset("/nonexistent-dataset");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kNotFound);
  }
  const fs::path empty = TempDir("empty");
  fs::create_directories(empty);
  try {
    ReadDataset(empty.string());
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
  }
  fs::remove_all(empty.parent_path());
}

TEST(DatasetTest, WriterKilledMidwayLeavesTheOldDatasetIntact) {
  const fs::path dir = TempDir("atomic");
  const Dataset old = MakeDataset(2, 20, 5);
  WriteDataset(dir.string(), old);
  // a real process writing a large dataset over it, killed while writing
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const Dataset big = MakeDataset(400, 5000, 6);
    const char go = 1;
    if (write(ready[1], &go, 1) != 1) _exit(3);
    WriteDataset(dir.string(), big);
    _exit(0);
  }
  char go = 0;
  ASSERT_EQ(read(ready[0], &go, 1), 1);
  // kill it once its temp directory is there, i.e. while it writes
  const fs::path temp = dir.string() + ".partial-" + std::to_string(child);
  for (int i = 0; i < 2000 && !fs::exists(temp / "data"); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_TRUE(fs::exists(temp / "data"));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  kill(child, SIGKILL);
  close(ready[0]);
  close(ready[1]);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the writer finished before it was killed";
  ExpectEqual(old, ReadDataset(dir.string()));
  // a new writer cleans up the killed one's temp directory
  const Dataset next = MakeDataset(1, 10, 7);
  WriteDataset(dir.string(), next);
  ExpectEqual(next, ReadDataset(dir.string()));
  int leftovers = 0;
  for (const auto& e : fs::directory_iterator(dir.parent_path())) leftovers += e.path() != dir;
  EXPECT_EQ(leftovers, 0);
  fs::remove_all(dir.parent_path());
}

}  // namespace
}  // namespace demogym
