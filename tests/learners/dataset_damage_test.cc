// A truncated, garbage or incomplete dataset (docs/design.md §6): an
// InvalidArgument naming the file, the episode and the missing or bad HDF5
// dataset, with what to do, and no HDF5 error stack on stderr. The damage is
// done to a real written file: cut in half, overwritten with random bytes,
// or edited with the HDF5 C API (a dataset deleted, one of another shape).
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/status.h"
#include "learners/dataset.h"

namespace demogym {
namespace {
namespace fs = std::filesystem;

constexpr int kSteps = 50;

class DatasetDamageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("demogym_dataset_damage_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    Dataset d;
    d.dataset_id = "demogym/test-v0";
    d.env_id = "CartPoleSwingUp-v0";
    d.provenance = {{"teacher", "bangbang-pd"}};
    d.observation_space.low = Eigen::VectorXd::Constant(4, -10);
    d.observation_space.high = Eigen::VectorXd::Constant(4, 10);
    d.action_space.low = Eigen::VectorXd::Constant(1, -20);
    d.action_space.high = Eigen::VectorXd::Constant(1, 20);
    for (int e = 0; e < 4; ++e) {
      Trajectory t;
      t.seed = e;
      t.observations = Eigen::MatrixXd::Random(kSteps + 1, 4);
      t.actions = Eigen::MatrixXd::Random(kSteps, 1);
      t.controller_actions = Eigen::MatrixXd::Random(kSteps + 1, 1);
      t.rewards = Eigen::VectorXd::Random(kSteps);
      t.terminations.assign(kSteps, 0);
      t.truncations.assign(kSteps, 0);
      d.episodes.push_back(t);
    }
    WriteDataset(dir_.string(), d);
    file_ = (dir_ / "data" / "main_data.hdf5").string();
    ASSERT_EQ(ReadDataset(dir_.string()).episodes.size(), 4u) << "the intact dataset reads";
  }
  void TearDown() override { fs::remove_all(dir_); }

  // ReadDataset's error: it must be INVALID_ARGUMENT, name the file and say
  // what to do, with nothing from HDF5 itself on stderr
  std::string ReadError() {
    ::testing::internal::CaptureStderr();
    std::string message;
    try {
      ReadDataset(dir_.string());
      ADD_FAILURE() << "the damaged dataset was read";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument) << e.what();
      message = e.what();
    }
    const std::string stderr_text = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(stderr_text, "") << "HDF5 printed its error stack";
    EXPECT_EQ(message.rfind(file_ + ": ", 0), 0u) << message;
    EXPECT_NE(message.find("collect it again (demogym collect), or this is not a demogym/Minari"),
              std::string::npos)
        << message;
    return message;
  }

  // Opens the file for writing with HDF5's C API (its own error printing
  // off, as the reader has it) and runs `edit` on it.
  template <typename Edit>
  void EditFile(Edit edit) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    const hid_t f = H5Fopen(file_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    edit(f);
    ASSERT_GE(H5Fclose(f), 0);
  }

  // Replaces dataset `path` by a float one of shape `dims`.
  static void Replace(hid_t f, const std::string& path, const std::vector<hsize_t>& dims) {
    ASSERT_GE(H5Ldelete(f, path.c_str(), H5P_DEFAULT), 0) << path;
    const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t set =
        H5Dcreate2(f, path.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(set, 0) << path;
    H5Dclose(set);
    H5Sclose(space);
  }

  fs::path dir_;
  std::string file_;
};

TEST_F(DatasetDamageTest, TruncatedFile) {
  fs::resize_file(file_, fs::file_size(file_) / 2);
  const std::string message = ReadError();
  EXPECT_NE(message.find("HDF5 cannot open it"), std::string::npos) << message;
  EXPECT_NE(message.find("truncated"), std::string::npos) << "HDF5's own reason: " << message;
}

TEST_F(DatasetDamageTest, GarbageBytes) {
  const auto size = fs::file_size(file_);
  std::mt19937 random(7);
  std::string bytes(size, '\0');
  for (char& c : bytes) c = static_cast<char>(random());
  std::ofstream(file_, std::ios::binary | std::ios::trunc) << bytes;
  const std::string message = ReadError();
  EXPECT_NE(message.find("it is not an HDF5 file"), std::string::npos) << message;
}

TEST_F(DatasetDamageTest, EpisodeWithoutActions) {
  EditFile([](hid_t f) { ASSERT_GE(H5Ldelete(f, "episode_3/actions", H5P_DEFAULT), 0); });
  const std::string message = ReadError();
  EXPECT_NE(message.find(": episode_3: it has no dataset 'actions'"), std::string::npos) << message;
}

TEST_F(DatasetDamageTest, EpisodeWithoutTruncationsOrItsGroup) {
  EditFile([](hid_t f) { ASSERT_GE(H5Ldelete(f, "episode_1/truncations", H5P_DEFAULT), 0); });
  EXPECT_NE(ReadError().find(": episode_1: it has no dataset 'truncations'"), std::string::npos);
  EditFile([](hid_t f) { ASSERT_GE(H5Ldelete(f, "episode_0", H5P_DEFAULT), 0); });
  EXPECT_NE(ReadError().find("metadata.json lists 4 episodes but episode_0 is missing"),
            std::string::npos);
}

TEST_F(DatasetDamageTest, WrongShapes) {
  // observations 3 wide for a 4-wide observation space
  EditFile([](hid_t f) { Replace(f, "episode_2/observations", {kSteps + 1, 3}); });
  std::string message = ReadError();
  EXPECT_NE(message.find(": episode_2: dataset 'observations' is 51 x 3; the observation space "
                         "has 4 columns"),
            std::string::npos)
      << message;
  // actions one row short of T
  EditFile([](hid_t f) {
    Replace(f, "episode_2/observations", {kSteps + 1, 4});
    Replace(f, "episode_1/actions", {kSteps - 1, 1});
  });
  message = ReadError();
  EXPECT_NE(message.find(": episode_1: dataset 'observations' has 51 rows for the 49 rows of "
                         "'actions'"),
            std::string::npos)
      << message;
  // a 3-D array
  EditFile([](hid_t f) {
    Replace(f, "episode_1/actions", {kSteps, 1});
    Replace(f, "episode_1/rewards", {kSteps, 1, 1});
  });
  message = ReadError();
  EXPECT_NE(message.find(": episode_1: dataset 'rewards' has 3 dimensions"), std::string::npos)
      << message;
  // flags that are not one per step
  EditFile([](hid_t f) {
    Replace(f, "episode_1/rewards", {kSteps});
    Replace(f, "episode_1/terminations", {kSteps + 3});
  });
  message = ReadError();
  EXPECT_NE(message.find(": episode_1: dataset 'terminations' has 53 entries for 50 steps"),
            std::string::npos)
      << message;
  // repaired, it reads again
  EditFile([](hid_t f) { Replace(f, "episode_1/terminations", {kSteps}); });
  EXPECT_EQ(ReadDataset(dir_.string()).episodes.size(), 4u);
}

TEST_F(DatasetDamageTest, StringsWhereNumbersBelong) {
  EditFile([](hid_t f) {
    ASSERT_GE(H5Ldelete(f, "episode_0/rewards", H5P_DEFAULT), 0);
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, 8);
    const hsize_t n = kSteps;
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t set =
        H5Dcreate2(f, "episode_0/rewards", type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    std::vector<char> text(8 * kSteps, 'x');
    ASSERT_GE(H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data()), 0);
    H5Dclose(set);
    H5Sclose(space);
    H5Tclose(type);
  });
  const std::string message = ReadError();
  EXPECT_NE(message.find(": episode_0: cannot read dataset 'rewards' as numbers"),
            std::string::npos)
      << message;
}

}  // namespace
}  // namespace demogym
